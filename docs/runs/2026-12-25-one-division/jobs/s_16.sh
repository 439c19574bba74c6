export PYTHONPATH=/tmp/site
bash .gpu/setup.sh
cp .gpu/scen.py /tmp/scen.py; cp .gpu/others.py /tmp/others.py
export PATH=$PATH:/usr/local/cuda/bin
A=$OUT/all.txt
{ echo "== main = $(cat .gpu/commit); od = main with one reciprocal for the stretch and 1/r; b87 = b87642b; date $(date -u +%FT%TZ)"; nvidia-smi --query-gpu=name,driver_version --format=csv,noheader; } >> $A
for f in .gpu/cubins/*.cubin; do cuobjdump -sass $f > /tmp/$(basename $f .cubin).sass 2>&1; python .gpu/sass_loop.py /tmp/$(basename $f .cubin).sass >> $A; done
rm -rf /tmp/t && cp -r tests /tmp/t
cd /tmp
echo "== CUDA tests, od; date $(date -u +%FT%TZ)" >> $A
PYTHONPATH=/tmp/site_od:/tmp/site WARP_PD_TEST_DEVICES=cuda:0 timeout 150 python -m pytest -q -p no:cacheprovider /tmp/t/test_one_division.py /tmp/t/test_bond_law.py /tmp/t/test_stencil.py /tmp/t/test_fast_math.py /tmp/t/test_damage.py /tmp/t/test_broken_bond_compression.py /tmp/t/test_ice_column_run.py 2>&1 | tail -3 >> $A
for r in 1 2; do for v in main od b87; do
  echo "-- $v round $r" >> $A
  timeout 60 /tmp/pd $v bench --device cuda --sizes 1000 --precision float32 --min-time 0.5 --numpy-max 0 --lammps-max 0 2>&1 | grep "ice_column " | cut -c1-150 >> $A
done; done
echo "== base case; date $(date -u +%FT%TZ)" >> $A
timeout 100 python /tmp/scen.py 2 main od b87 >> $A 2>&1
for r in 1 2; do for v in main od; do
  echo "-- $v blocks round $r; date $(date -u +%FT%TZ)" >> $A
  timeout 80 /tmp/pd $v bench --device cuda --sizes 10000000 --no-ice --precision float32 --layout stencil --layout explicit --min-time 0.5 --numpy-max 0 --lammps-max 0 2>&1 | grep "block-1e+07" | cut -c1-150 >> $A
done; done
echo "== beam, bar, crushing; date $(date -u +%FT%TZ)" >> $A
timeout 120 python /tmp/others.py 1 main od >> $A 2>&1
echo "== end $(date -u +%FT%TZ)" >> $A
cat $A

export PYTHONPATH=/tmp/site
bash .gpu/setup.sh
cp .gpu/scen.py /tmp/scen.py; cp .gpu/others.py /tmp/others.py
export PATH=$PATH:/usr/local/cuda/bin
for f in .gpu/cubin/*.cubin; do cuobjdump -sass $f > $OUT/$(basename $f .cubin).sass 2>&1; done
A=$OUT/all.txt
{ echo "== main = $(cat .gpu/commit); v2 = main with bonds at rest skipped after their square roots, and the force added by a select; base = 4238d3a; date $(date -u +%FT%TZ)"; nvidia-smi --query-gpu=name,driver_version --format=csv,noheader; } >> $A
rm -rf /tmp/t && cp -r tests /tmp/t
cd /tmp
echo "== CUDA tests, v2" >> $A
PYTHONPATH=/tmp/site_v2:/tmp/site WARP_PD_TEST_DEVICES=cuda:0 timeout 150 python -m pytest -q -p no:cacheprovider /tmp/t/test_bond_law.py /tmp/t/test_stencil.py /tmp/t/test_damage.py /tmp/t/test_determinism.py /tmp/t/test_stepper.py /tmp/t/test_short_range.py /tmp/t/test_ice_column_run.py 2>&1 | tail -3 >> $A
for r in 1 2 3; do for v in main v2; do
  echo "-- $v round $r" >> $A
  timeout 60 /tmp/pd $v bench --device cuda --sizes 1000 --precision float32 --min-time 0.5 --numpy-max 0 --lammps-max 0 2>&1 | grep "ice_column " | cut -c1-150 >> $A
done; done
for r in 1 2; do for v in main v2; do
  echo "-- $v blocks round $r" >> $A
  timeout 80 /tmp/pd $v bench --device cuda --sizes 1000000 --sizes 10000000 --no-ice --precision float32 --layout stencil --layout explicit --min-time 0.5 --numpy-max 0 --lammps-max 0 2>&1 | grep "block-1e+0[67]" | cut -c1-150 >> $A
done; done
echo "== base case" >> $A
timeout 100 python /tmp/scen.py 2 main v2 >> $A 2>&1
echo "== base case, stencil layout" >> $A
SETS='numerics.bond_layout="stencil"' timeout 60 python /tmp/scen.py 1 main v2 >> $A 2>&1
echo "== beam, bar, crushing" >> $A
timeout 150 python /tmp/others.py 1 main v2 >> $A 2>&1
cat $A

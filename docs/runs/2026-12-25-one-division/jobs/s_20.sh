export PYTHONPATH=/tmp/site
bash .gpu/setup.sh
cp .gpu/scen.py /tmp/scen.py; cp .gpu/others.py /tmp/others.py
A=$OUT/all.txt
{ echo "== main = $(cat .gpu/commit); r80 = main with the float32 bond kernel capped at 80 registers; u3 = r80 with 3 slots a batch; date $(date -u +%FT%TZ)"; nvidia-smi --query-gpu=name,driver_version --format=csv,noheader; } >> $A
rm -rf /tmp/t && cp -r tests /tmp/t
cd /tmp
echo "== CUDA tests, main; date $(date -u +%FT%TZ)" >> $A
WARP_PD_TEST_DEVICES=cuda:0 timeout 100 python -m pytest -q -p no:cacheprovider /tmp/t/test_rounded.py /tmp/t/test_one_division.py /tmp/t/test_fast_math.py /tmp/t/test_bond_law.py 2>&1 | tail -3 >> $A
for r in 1 2; do for v in main r80 u3; do
  echo "-- $v round $r" >> $A
  timeout 60 /tmp/pd $v bench --device cuda --sizes 1000 --precision float32 --min-time 0.5 --numpy-max 0 --lammps-max 0 2>&1 | grep "ice_column " | cut -c1-150 >> $A
done; done
echo "== base case; date $(date -u +%FT%TZ)" >> $A
timeout 100 python /tmp/scen.py 2 main r80 u3 >> $A 2>&1
echo "-- main blocks; date $(date -u +%FT%TZ)" >> $A
timeout 80 /tmp/pd main bench --device cuda --sizes 10000000 --no-ice --precision float32 --layout stencil --layout explicit --min-time 0.5 --numpy-max 0 --lammps-max 0 2>&1 | grep "block-1e+07" | cut -c1-150 >> $A
echo "== end $(date -u +%FT%TZ)" >> $A
cat $A

export PYTHONPATH=/tmp/site
bash .gpu/setup.sh
cp .gpu/scen.py /tmp/scen.py; cp .gpu/others.py /tmp/others.py
A=$OUT/all.txt
{ echo "== main = $(cat .gpu/commit); prev = c5d769f (dfde42b's kernels); date $(date -u +%FT%TZ)"; nvidia-smi --query-gpu=name,driver_version --format=csv,noheader; } >> $A
rm -rf /tmp/t && cp -r tests /tmp/t
cd /tmp
echo "== CUDA tests, main; date $(date -u +%FT%TZ)" >> $A
WARP_PD_TEST_DEVICES=cuda:0 timeout 30 python -m pytest -q -p no:cacheprovider /tmp/t/test_bench.py -k "registers or lanes" 2>&1 | tail -2 >> $A
WARP_PD_TEST_DEVICES=cuda:0 timeout 90 python -m pytest -q -p no:cacheprovider /tmp/t/test_rounded.py /tmp/t/test_one_division.py /tmp/t/test_bond_law.py /tmp/t/test_ice_column_run.py /tmp/t/test_contact.py /tmp/t/test_determinism.py 2>&1 | tail -3 >> $A
for r in 1 2; do for v in main prev; do
  echo "-- $v round $r" >> $A
  timeout 60 /tmp/pd $v bench --device cuda --sizes 1000 --precision float32 --min-time 0.5 --numpy-max 0 --lammps-max 0 2>&1 | grep "ice_column " | cut -c1-150 >> $A
done; done
echo "== base case; date $(date -u +%FT%TZ)" >> $A
timeout 100 python /tmp/scen.py 3 main prev >> $A 2>&1
echo "== beam, bar, crushing; date $(date -u +%FT%TZ)" >> $A
timeout 80 python /tmp/others.py 1 main prev >> $A 2>&1
echo "== end $(date -u +%FT%TZ)" >> $A
cat $A

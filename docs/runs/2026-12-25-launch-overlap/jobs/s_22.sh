export PYTHONPATH=/tmp/site
bash .gpu/setup.sh
cp .gpu/scen.py /tmp/scen.py; cp .gpu/others.py /tmp/others.py
A=$OUT/all.txt
{ echo "== main = $(cat .gpu/commit); off = main with numerics.launch_overlap false by default; prev = 7e04cf5; date $(date -u +%FT%TZ)"; nvidia-smi --query-gpu=name,driver_version --format=csv,noheader; } >> $A
rm -rf /tmp/t && cp -r tests /tmp/t
cd /tmp
echo "== CUDA tests, main; date $(date -u +%FT%TZ)" >> $A
WARP_PD_TEST_DEVICES=cuda:0 timeout 200 python -m pytest -q -p no:cacheprovider /tmp/t/test_graph_overlap.py /tmp/t/test_contact.py /tmp/t/test_determinism.py /tmp/t/test_ice_column_run.py /tmp/t/test_run_ahead.py /tmp/t/test_stepper.py /tmp/t/test_short_range.py 2>&1 | tail -15 >> $A
for r in 1 2; do for v in main off prev; do
  echo "-- $v round $r" >> $A
  timeout 60 /tmp/pd $v bench --device cuda --sizes 1000 --precision float32 --min-time 0.5 --numpy-max 0 --lammps-max 0 --json /tmp/b_$v.json 2>&1 | grep "ice_column " | cut -c1-150 >> $A
  python -c "import json; r=[x for x in json.load(open('/tmp/b_$v.json')) if x['case']=='ice_column'][0]; print('   kernels/step', r.get('kernels_per_step'), 'programmatic edges', r.get('programmatic_edges'))" >> $A 2>&1
done; done
echo "== base case; date $(date -u +%FT%TZ)" >> $A
timeout 120 python /tmp/scen.py 3 main off prev >> $A 2>&1
echo "== beam, bar, crushing; date $(date -u +%FT%TZ)" >> $A
timeout 80 python /tmp/others.py 1 main off >> $A 2>&1
for v in main off; do
echo "-- $v blocks; date $(date -u +%FT%TZ)" >> $A
timeout 80 /tmp/pd $v bench --device cuda --sizes 10000000 --no-ice --precision float32 --layout stencil --layout explicit --min-time 0.5 --numpy-max 0 --lammps-max 0 2>&1 | grep "block-1e+07" | cut -c1-150 >> $A
done
echo "== end $(date -u +%FT%TZ)" >> $A
cat $A

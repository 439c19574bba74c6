export PYTHONPATH=/tmp/site
bash .gpu/setup.sh
cp .gpu/scen.py /tmp/scen.py; cp .gpu/others.py /tmp/others.py
A=$OUT/all.txt
{ echo "== main = $(cat .gpu/commit); pre = main with the model's loads before the wait; off = main with numerics.launch_overlap false by default; date $(date -u +%FT%TZ)"; nvidia-smi --query-gpu=name,driver_version --format=csv,noheader; } >> $A
rm -rf /tmp/t && cp -r tests /tmp/t
cd /tmp
echo "== CUDA tests, main; date $(date -u +%FT%TZ)" >> $A
WARP_PD_TEST_DEVICES=cuda:0 timeout 200 python -m pytest -q -p no:cacheprovider /tmp/t/test_graph_overlap.py /tmp/t/test_contact.py /tmp/t/test_determinism.py /tmp/t/test_ice_column_run.py /tmp/t/test_run_ahead.py /tmp/t/test_checkpoint.py /tmp/t/test_short_range.py /tmp/t/test_energy.py /tmp/t/test_three_point_bending.py 2>&1 | tail -4 >> $A
echo "== CUDA tests, pre; date $(date -u +%FT%TZ)" >> $A
PYTHONPATH=/tmp/site_pre:/tmp/site WARP_PD_TEST_DEVICES=cuda:0 timeout 100 python -m pytest -q -p no:cacheprovider /tmp/t/test_graph_overlap.py /tmp/t/test_contact.py /tmp/t/test_ice_column_run.py 2>&1 | tail -4 >> $A
for r in 1 2; do for v in main pre off; do
  echo "-- $v round $r" >> $A
  timeout 60 /tmp/pd $v bench --device cuda --sizes 1000 --precision float32 --min-time 0.5 --numpy-max 0 --lammps-max 0 --json /tmp/b_$v.json 2>&1 | grep "ice_column " | cut -c1-150 >> $A
  python -c "import json; r=[x for x in json.load(open('/tmp/b_$v.json')) if x['case']=='ice_column'][0]; print('   kernels/step', r.get('kernels_per_step'), 'programmatic edges', r.get('programmatic_edges'))" >> $A 2>&1
done; done
echo "== base case; date $(date -u +%FT%TZ)" >> $A
timeout 120 python /tmp/scen.py 3 main pre off >> $A 2>&1
echo "== beam, bar, crushing; date $(date -u +%FT%TZ)" >> $A
timeout 100 python /tmp/others.py 1 main pre off >> $A 2>&1
echo "== sweep; date $(date -u +%FT%TZ)" >> $A
n=0; for v in main off main off; do n=$((n+1))
  rm -rf /tmp/sw_$n; s=$(date +%s.%N); timeout 60 /tmp/pd $v sweep bar --grid material.youngs_modulus_Pa=0.89e9,1.2e9 --device cuda --out /tmp/sw_$n > /tmp/sw_$n.log 2>&1; rc=$?
  e=$(date +%s.%N); echo "sweep $v rc $rc process $(python -c "print(round($e-$s,3))") s" >> $A; tail -4 /tmp/sw_$n.log | cut -c1-200 >> $A
done
echo "== end $(date -u +%FT%TZ)" >> $A
cat $A

export PYTHONPATH=/tmp/site
A=$OUT/all.txt
rm -rf /tmp/t && cp -r tests /tmp/t
cd /tmp
echo "== sweep bar, whole process; date $(date -u +%FT%TZ)" >> $A
for v in base main base main; do
  rm -rf /tmp/sw_$v; s=$(date +%s.%N); timeout 60 /tmp/pd $v sweep bar --grid material.youngs_modulus_Pa=0.89e9,1.2e9 --device cuda --out /tmp/sw_$v > /tmp/sw_$v.log 2>&1; rc=$?
  e=$(date +%s.%N); echo "sweep $v rc $rc process $(python -c "print(round($e-$s,3))") s" >> $A; tail -4 /tmp/sw_$v.log >> $A
done
echo "== ncu, the base case 0.5 s, main, graph nodes, warm caches; date $(date -u +%FT%TZ)" >> $A
timeout 200 ncu --graph-profiling node --cache-control none --clock-control none --metrics gpu__time_duration.sum,sm__warps_active.avg.pct_of_peak_sustained_active -k regex:"bond_force|point_update" --launch-skip 3000 --launch-count 6 /tmp/pd main scenario ice_column --device cuda --duration 0.5 --quiet --out /tmp/ncu_run --set output.snapshot_interval_s=0.0 2>&1 | grep -E "bond_force|point_update|gpu__time|warps_active|==PROF==|rror" | cut -c1-160 >> $A
echo "== CUDA tests, main; date $(date -u +%FT%TZ)" >> $A
WARP_PD_TEST_DEVICES=cuda:0 timeout 300 python -m pytest -q -p no:cacheprovider -k cuda /tmp/t 2>&1 | tail -15 >> $A
cat $A

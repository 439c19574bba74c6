export PYTHONPATH=/tmp/site
bash .gpu/setup.sh
cp .gpu/scen.py /tmp/scen.py; cp .gpu/others.py /tmp/others.py
export PATH=$PATH:/usr/local/cuda/bin
A=$OUT/all.txt
{ echo "== main = $(cat .gpu/commit); r80 = 8156328 with the float32 bond kernel capped at 80 registers; rd = main with the branchless exactly rounded length and reciprocal; date $(date -u +%FT%TZ)"; nvidia-smi --query-gpu=name,driver_version --format=csv,noheader; } >> $A
echo "== stall reasons of job d's report (raw page)" >> $A
ncu --import .gpu/rep/base_case.ncu-rep --page raw > $OUT/d_raw.txt 2>&1
grep -E "bond_force|point_update|smsp__average_warp_latency_issue_stalled|smsp__average_warps_issue_stalled_.*_per_issue_active|sm__cycles_active\.(avg|max|min)|smsp__pcsamp_warps_issue_stalled" $OUT/d_raw.txt | grep -v "not_issued" | awk '{ if ($NF+0 > 0.05 || /kernel/) print }' | cut -c1-140 >> $A
for f in .gpu/cubins/*.cubin; do cuobjdump -sass $f > $OUT/$(basename $f .cubin).sass 2>&1; python .gpu/sass_loop.py $OUT/$(basename $f .cubin).sass >> $A; done
rm -rf /tmp/t && cp -r tests /tmp/t
cd /tmp
echo "== CUDA tests, rd; date $(date -u +%FT%TZ)" >> $A
PYTHONPATH=/tmp/site_rd:/tmp/site WARP_PD_TEST_DEVICES=cuda:0 timeout 150 python -m pytest -q -p no:cacheprovider /tmp/t/test_rounded.py /tmp/t/test_one_division.py /tmp/t/test_bond_law.py /tmp/t/test_stencil.py /tmp/t/test_damage.py /tmp/t/test_broken_bond_compression.py /tmp/t/test_ice_column_run.py 2>&1 | tail -4 >> $A
for r in 1 2; do for v in main rd r80; do
  echo "-- $v round $r" >> $A
  timeout 60 /tmp/pd $v bench --device cuda --sizes 1000 --precision float32 --min-time 0.5 --numpy-max 0 --lammps-max 0 2>&1 | grep "ice_column " | cut -c1-150 >> $A
done; done
echo "== base case; date $(date -u +%FT%TZ)" >> $A
timeout 100 python /tmp/scen.py 2 main rd r80 >> $A 2>&1
for r in 1 2; do for v in main rd; do
  echo "-- $v blocks round $r" >> $A
  timeout 80 /tmp/pd $v bench --device cuda --sizes 10000000 --no-ice --precision float32 --layout stencil --layout explicit --min-time 0.5 --numpy-max 0 --lammps-max 0 2>&1 | grep "block-1e+07" | cut -c1-150 >> $A
done; done
echo "== beam, bar, crushing" >> $A
timeout 120 python /tmp/others.py 1 main rd >> $A 2>&1
echo "== ncu per SM, rd; date $(date -u +%FT%TZ)" >> $A
timeout 200 ncu --graph-profiling node --cache-control none --clock-control none -k regex:"bond_force|point_update" --launch-skip 3000 --launch-count 2 --metrics sm__cycles_active.max,sm__cycles_active.min,sm__cycles_active.avg,sm__ctas_launched.max,sm__ctas_launched.min,smsp__inst_executed.max,smsp__inst_executed.min,smsp__inst_executed.avg,gpc__cycles_elapsed.max,smsp__warps_launched.max,smsp__warps_launched.min,gpu__time_duration.sum /tmp/pd rd scenario ice_column --device cuda --duration 0.5 --quiet --out /tmp/ncu_run --set output.snapshot_interval_s=0.0 2>&1 | grep -vE "^==PROF==|^ *-" | cut -c1-140 >> $A
echo "== end $(date -u +%FT%TZ)" >> $A
cat $A

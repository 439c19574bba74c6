export PYTHONPATH=/tmp/site
bash .gpu/setup.sh
cp .gpu/scen.py /tmp/scen.py; cp .gpu/others.py /tmp/others.py
export PATH=$PATH:/usr/local/cuda/bin
A=$OUT/all.txt
{ echo "== main = $(cat .gpu/commit); b128, b64 = main with CUDA blocks of 128, 64 threads; date $(date -u +%FT%TZ)"; nvidia-smi --query-gpu=name,driver_version --format=csv,noheader; } >> $A
cd /tmp
for r in 1 2; do for v in main b128 b64; do
  echo "-- $v round $r" >> $A
  timeout 60 /tmp/pd $v bench --device cuda --sizes 1000 --precision float32 --min-time 0.5 --numpy-max 0 --lammps-max 0 2>&1 | grep "ice_column " | cut -c1-150 >> $A
done; done
echo "== base case; date $(date -u +%FT%TZ)" >> $A
timeout 100 python /tmp/scen.py 2 main b128 b64 >> $A 2>&1
echo "== base case, stencil layout" >> $A
SETS='numerics.bond_layout="stencil"' timeout 60 python /tmp/scen.py 1 main >> $A 2>&1
echo "== ncu, main, the base case 0.5 s, graph nodes 3001-3004; date $(date -u +%FT%TZ)" >> $A
timeout 240 ncu --graph-profiling node --cache-control none --clock-control none -k regex:"bond_force|point_update" --launch-skip 3000 --launch-count 4 --section SpeedOfLight --section LaunchStats --section Occupancy --section SchedulerStats --section WarpStateStats --section InstructionStats --section MemoryWorkloadAnalysis --section SourceCounters -o $OUT/base_case /tmp/pd main scenario ice_column --device cuda --duration 0.5 --quiet --out /tmp/ncu_run --set output.snapshot_interval_s=0.0 > /tmp/ncu.log 2>&1
tail -5 /tmp/ncu.log >> $A
ncu --import $OUT/base_case.ncu-rep --page details > $OUT/ncu_details.txt 2>&1
grep -E "bond_force|point_update|Duration|Warp Cycles Per Issued|Issued Warp|No Eligible|Active Warps Per|Eligible Warps|Executed Ipc A|L1/TEX Hit|L2 Hit|Registers Per|Block Size|Waves Per|Achieved Occ|Stall|Memory Throughput|Compute \(SM\)" $OUT/ncu_details.txt | cut -c1-150 >> $A
echo "== end $(date -u +%FT%TZ)" >> $A
cat $A

A=$OUT/all.txt
[ -d /tmp/site_H ] || { echo "machine was cold" >> $A; exit 1; }
cd /tmp
cp $OLDPWD/.gpu/prof.py /tmp/prof.py
for v in main H; do echo "== one_division_error, $v, cuda; date $(date -u +%FT%TZ)" >> $A
  PYTHONPATH=/tmp/site_$v:/tmp/site timeout 60 python /tmp/bx/benchmarks/one_division_error.py --device cuda >> $A 2>&1; done
echo "== CUDA tests, H, every test with a cuda parameter; date $(date -u +%FT%TZ)" >> $A
export PYTHONPATH=/tmp/site_H:/tmp/site
WARP_PD_TEST_DEVICES=cuda:0 timeout 170 python -m pytest -q -p no:cacheprovider /tmp/t -k cuda -x 2>&1 | tail -6 >> $A
cp /work/main/.gpu/prof.py /tmp/prof.py 2>/dev/null || true
for v in main H; do
  echo "== ncu, $v, stencil 1e7 block, one plain launch of the bond kernel; date $(date -u +%FT%TZ)" >> $A
  if [ "$v" = main ]; then export PYTHONPATH=/tmp/site; else export PYTHONPATH=/tmp/site_$v:/tmp/site; fi
  timeout 150 ncu --clock-control none -k regex:bond_force --launch-skip 2 --launch-count 1 --section SpeedOfLight --section Occupancy --section SchedulerStats --section WarpStateStats --section InstructionStats --section LaunchStats --section MemoryWorkloadAnalysis python /tmp/prof.py 10000000 stencil cuda:0 > $OUT/ncu_$v.txt 2>&1
  grep -E "Duration|Registers Per|Block Size|Achieved Occupancy|Issue Slots Busy|Issued Warp Per|Eligible Warps|Warp Cycles Per Issued|Executed Instructions  |DRAM Throughput|Memory Throughput|L1/TEX Hit|L2 Hit|Compute \(SM\)" $OUT/ncu_$v.txt >> $A
done
echo "== beam, bar, crushing, two rounds; date $(date -u +%FT%TZ)" >> $A
export PYTHONPATH=/tmp/site
timeout 120 python /tmp/others.py 2 main H >> $A 2>&1
echo "== end $(date -u +%FT%TZ)" >> $A
cat $A

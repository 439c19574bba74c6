export PYTHONPATH=/tmp/site
bash .gpu/setup.sh
cp .gpu/scen.py /tmp/scen.py; cp .gpu/others.py /tmp/others.py; cp .gpu/prof.py /tmp/prof.py
A=$OUT/all.txt
{ echo "== main = $(cat .gpu/commit); B = aded0cc (the wide addressing, the slot rows, the offset records with the stiffness); A = B with c computed per bond; B56, B48 = B capped at 56, 48 registers; date $(date -u +%FT%TZ)"; nvidia-smi --query-gpu=name,driver_version --format=csv,noheader; } >> $A
rm -rf /tmp/t && cp -r tests /tmp/t
cd /tmp
blocks() { echo "-- $1 blocks $2; date $(date -u +%FT%TZ)" >> $A
  timeout 80 /tmp/pd $1 bench --device cuda --sizes 10000000 --no-ice --precision float32 $2 --min-time 0.5 --numpy-max 0 --lammps-max 0 2>&1 | grep "block-1e+07" | cut -c1-150 >> $A; }
for v in main B A; do blocks $v "--layout stencil --layout explicit"; done
for v in B56 B48; do blocks $v "--layout stencil"; done
for v in main B; do blocks $v "--layout stencil --layout explicit"; done
for r in 1 2; do for v in main B; do
  echo "-- $v ice round $r" >> $A
  timeout 60 /tmp/pd $v bench --device cuda --sizes 1000 --precision float32 --min-time 0.5 --numpy-max 0 --lammps-max 0 2>&1 | grep "ice_column " | cut -c1-150 >> $A
done; done
echo "== base case; date $(date -u +%FT%TZ)" >> $A
timeout 90 python /tmp/scen.py 2 main B >> $A 2>&1
for v in main B; do
  echo "-- $v sheet in motion, 10 layers; date $(date -u +%FT%TZ)" >> $A
  timeout 60 /tmp/pd $v bench --device cuda --sizes 1000 --ice-layers 10 --settle 0.03 --precision float32 --min-time 0.5 --numpy-max 0 --lammps-max 0 2>&1 | grep "ice-10lay" | cut -c1-150 >> $A
done
echo "== CUDA tests, B; date $(date -u +%FT%TZ)" >> $A
export PYTHONPATH=/tmp/site_B:/tmp/site
WARP_PD_TEST_DEVICES=cuda:0 timeout 200 python -m pytest -q -p no:cacheprovider /tmp/t/test_addressing.py /tmp/t/test_stencil.py /tmp/t/test_bond_law.py /tmp/t/test_damage.py /tmp/t/test_one_division.py /tmp/t/test_graph_overlap.py /tmp/t/test_checkpoint.py /tmp/t/test_surface_correction.py /tmp/t/test_extremes.py -k cuda 2>&1 | tail -4 >> $A
for v in main B; do
  echo "== ncu, $v, stencil 1e6 block, one plain launch of the bond kernel; date $(date -u +%FT%TZ)" >> $A
  if [ $v = main ]; then export PYTHONPATH=/tmp/site; else export PYTHONPATH=/tmp/site_B:/tmp/site; fi
  timeout 120 ncu --clock-control none -k regex:bond_force --launch-skip 2 --launch-count 1 --section SpeedOfLight --section Occupancy --section SchedulerStats --section WarpStateStats --section InstructionStats --section LaunchStats python /tmp/prof.py 1000000 stencil cuda:0 > $OUT/ncu_$v.txt 2>&1
  grep -E "Duration|Registers Per|Achieved Occupancy|Issue Slots Busy|Issued Warp Per|Eligible Warps|Warp Cycles Per Issued|Executed Instructions  |DRAM Throughput|Compute \(SM\)" $OUT/ncu_$v.txt >> $A
done
echo "== end $(date -u +%FT%TZ)" >> $A
cat $A

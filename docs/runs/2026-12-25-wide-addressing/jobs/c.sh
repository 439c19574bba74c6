export PYTHONPATH=/tmp/site
bash .gpu/setup.sh
cp .gpu/scen.py /tmp/scen.py; cp .gpu/others.py /tmp/others.py
A=$OUT/all.txt
{ echo "== main = $(cat .gpu/commit); B = aded0cc; C = 4b09875 (stencil: 1/r from rsqrt); D = 7ae061f (explicit: 1/r, 1/r0 from rsqrt); date $(date -u +%FT%TZ)"; nvidia-smi --query-gpu=name,driver_version --format=csv,noheader; } >> $A
rm -rf /tmp/t && cp -r tests /tmp/t
cd /tmp
blocks() { echo "-- $1 blocks $2; date $(date -u +%FT%TZ)" >> $A
  timeout 80 /tmp/pd $1 bench --device cuda --sizes 10000000 --no-ice --precision float32 $2 --min-time 0.5 --numpy-max 0 --lammps-max 0 2>&1 | grep "block-1e+07" | cut -c1-150 >> $A; }
for v in main B C D main D; do blocks $v "--layout stencil --layout explicit"; done
for r in 1 2; do for v in main C D; do
  echo "-- $v ice round $r" >> $A
  timeout 60 /tmp/pd $v bench --device cuda --sizes 1000 --precision float32 --min-time 0.5 --numpy-max 0 --lammps-max 0 2>&1 | grep "ice_column " | cut -c1-150 >> $A
done; done
echo "== base case; date $(date -u +%FT%TZ)" >> $A
timeout 100 python /tmp/scen.py 2 main C D >> $A 2>&1
for v in main D; do
  echo "-- $v sheet in motion, 10 layers; date $(date -u +%FT%TZ)" >> $A
  timeout 60 /tmp/pd $v bench --device cuda --sizes 1000 --ice-layers 10 --settle 0.03 --precision float32 --min-time 0.5 --numpy-max 0 --lammps-max 0 2>&1 | grep "ice-10lay" | cut -c1-150 >> $A
done
echo "== beam, bar, crushing; date $(date -u +%FT%TZ)" >> $A
timeout 80 python /tmp/others.py 1 main D >> $A 2>&1
echo "== CUDA tests, D; date $(date -u +%FT%TZ)" >> $A
export PYTHONPATH=/tmp/site_D:/tmp/site
WARP_PD_TEST_DEVICES=cuda:0 timeout 150 python -m pytest -q -p no:cacheprovider /tmp/t/test_rounded.py /tmp/t/test_one_division.py /tmp/t/test_addressing.py /tmp/t/test_stencil.py /tmp/t/test_bond_law.py /tmp/t/test_damage.py /tmp/t/test_graph_overlap.py /tmp/t/test_extremes.py /tmp/t/test_broken_bond_compression.py /tmp/t/test_elasticity.py -k cuda 2>&1 | tail -4 >> $A
echo "== end $(date -u +%FT%TZ)" >> $A
cat $A

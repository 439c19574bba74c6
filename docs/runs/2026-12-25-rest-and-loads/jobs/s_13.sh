export PYTHONPATH=/tmp/site
bash .gpu/setup.sh
cp .gpu/scen.py /tmp/scen.py; cp .gpu/others.py /tmp/others.py
A=$OUT/all.txt
{ echo "== main = $(cat .gpu/commit); v2 = bonds at rest skipped after their square roots, the force added by a select; v3 = v2 with the force added under one branch; date $(date -u +%FT%TZ)"; nvidia-smi --query-gpu=name,driver_version --format=csv,noheader; } >> $A
rm -rf /tmp/t && cp -r tests /tmp/t
cd /tmp
echo "== CUDA tests, v3" >> $A
PYTHONPATH=/tmp/site_v3:/tmp/site WARP_PD_TEST_DEVICES=cuda:0 timeout 100 python -m pytest -q -p no:cacheprovider /tmp/t/test_bond_law.py /tmp/t/test_damage.py /tmp/t/test_short_range.py 2>&1 | tail -3 >> $A
echo "== bar and crushing (1 s), three rounds" >> $A
CASES="bar ice_column_crushing" timeout 200 python /tmp/others.py 3 main v2 v3 >> $A 2>&1
for r in 1 2; do for v in main v2 v3; do
  echo "-- $v round $r" >> $A
  timeout 60 /tmp/pd $v bench --device cuda --sizes 1000 --precision float32 --min-time 0.5 --numpy-max 0 --lammps-max 0 2>&1 | grep "ice_column " | cut -c1-150 >> $A
done; done
for v in main v2 v3; do
  echo "-- $v 1e7 blocks" >> $A
  timeout 80 /tmp/pd $v bench --device cuda --sizes 10000000 --no-ice --precision float32 --layout stencil --layout explicit --min-time 0.5 --numpy-max 0 --lammps-max 0 2>&1 | grep "block-1e+0[67]" | cut -c1-150 >> $A
done
echo "== base case" >> $A
timeout 100 python /tmp/scen.py 1 main v2 v3 >> $A 2>&1
cat $A

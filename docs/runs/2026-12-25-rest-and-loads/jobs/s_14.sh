export PYTHONPATH=/tmp/site
bash .gpu/setup.sh
cp .gpu/scen.py /tmp/scen.py; cp .gpu/others.py /tmp/others.py
A=$OUT/all.txt
{ echo "== main = $(cat .gpu/commit); v5 = bonds at rest (and broken ones in tension) skipped after their square roots, the force added by a select; date $(date -u +%FT%TZ)"; nvidia-smi --query-gpu=name,driver_version --format=csv,noheader; } >> $A
rm -rf /tmp/t && cp -r tests /tmp/t
cd /tmp
echo "== CUDA tests, v5" >> $A
PYTHONPATH=/tmp/site_v5:/tmp/site WARP_PD_TEST_DEVICES=cuda:0 timeout 100 python -m pytest -q -p no:cacheprovider /tmp/t/test_bond_law.py /tmp/t/test_damage.py /tmp/t/test_short_range.py 2>&1 | tail -3 >> $A
echo "== crushing (1 s), four rounds" >> $A
CASES="ice_column_crushing" timeout 150 python /tmp/others.py 4 main v5 >> $A 2>&1
for v in main v5; do
  echo "-- $v" >> $A
  timeout 60 /tmp/pd $v bench --device cuda --sizes 1000 --precision float32 --min-time 0.5 --numpy-max 0 --lammps-max 0 2>&1 | grep "ice_column " | cut -c1-150 >> $A
done
cat $A

export PYTHONPATH=/tmp/site
bash .gpu/setup.sh
cp .gpu/scen.py /tmp/scen.py; cp .gpu/others.py /tmp/others.py
A=$OUT/all.txt
{ echo "== base = e8f30e3; main = $(cat .gpu/commit); pu = main with the point update's loads first, u and v stored once; date $(date -u +%FT%TZ)"; nvidia-smi --query-gpu=name,driver_version --format=csv,noheader; } >> $A
rm -rf /tmp/t && cp -r tests /tmp/t
cd /tmp
echo "== CUDA tests, pu" >> $A
PYTHONPATH=/tmp/site_pu:/tmp/site WARP_PD_TEST_DEVICES=cuda:0 timeout 120 python -m pytest -q -p no:cacheprovider /tmp/t/test_contact.py /tmp/t/test_determinism.py 2>&1 | tail -3 >> $A
for r in 1 2; do for v in base main pu; do
  echo "-- $v round $r" >> $A
  timeout 60 /tmp/pd $v bench --device cuda --sizes 1000 --precision float32 --min-time 0.5 --numpy-max 0 --lammps-max 0 2>&1 | grep "ice_column " | cut -c1-150 >> $A
done; done
echo "== base case" >> $A
timeout 100 python /tmp/scen.py 2 base main pu >> $A 2>&1
echo "== beam, bar, crushing" >> $A
timeout 60 python /tmp/others.py 1 base pu >> $A 2>&1
cat $A

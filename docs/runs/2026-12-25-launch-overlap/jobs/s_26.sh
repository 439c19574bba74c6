export PYTHONPATH=/tmp/site
bash .gpu/setup.sh
cp .gpu/scen.py /tmp/scen.py
A=$OUT/all.txt
{ echo "== main = $(cat .gpu/commit); prev = 7e04cf5; date $(date -u +%FT%TZ)"; nvidia-smi --query-gpu=name,driver_version --format=csv,noheader; } >> $A
rm -rf /tmp/t && cp -r tests /tmp/t
cd /tmp
echo "== CUDA tests, main; date $(date -u +%FT%TZ)" >> $A
WARP_PD_TEST_DEVICES=cuda:0 timeout 120 python -m pytest -q -p no:cacheprovider /tmp/t/test_graph_overlap.py /tmp/t/test_contact.py /tmp/t/test_ice_column_run.py 2>&1 | tail -3 >> $A
echo "== base case; date $(date -u +%FT%TZ)" >> $A
timeout 40 python /tmp/scen.py 1 main prev >> $A 2>&1
echo "== end $(date -u +%FT%TZ)" >> $A
cat $A

export PYTHONPATH=/tmp/site
bash .gpu/setup.sh
cp .gpu/scen.py /tmp/scen.py
A=$OUT/all.txt
{ echo "== main = $(cat .gpu/commit); prev = 7e04cf5; date $(date -u +%FT%TZ)"; nvidia-smi --query-gpu=name,driver_version --format=csv,noheader; } >> $A
rm -rf /tmp/t && cp -r tests /tmp/t
cd /tmp
echo "== CUDA tests, main; date $(date -u +%FT%TZ)" >> $A
WARP_PD_TEST_DEVICES=cuda:0 timeout 150 python -m pytest -q -p no:cacheprovider /tmp/t/test_graph_overlap.py /tmp/t/test_contact.py /tmp/t/test_ice_column_run.py /tmp/t/test_bench.py /tmp/t/test_stencil.py 2>&1 | tail -3 >> $A
echo "== base case; date $(date -u +%FT%TZ)" >> $A
timeout 60 python /tmp/scen.py 2 main prev >> $A 2>&1
for v in main prev; do
echo "-- $v blocks; date $(date -u +%FT%TZ)" >> $A
timeout 80 /tmp/pd $v bench --device cuda --sizes 10000000 --no-ice --precision float32 --layout stencil --layout explicit --min-time 0.5 --numpy-max 0 --lammps-max 0 --json /tmp/blk_$v.json 2>&1 | grep "block-1e+07" | cut -c1-150 >> $A
python -c "import json; [print('   ', r['bond_layout'], 'kernels/step', r.get('kernels_per_step'), 'programmatic edges', r.get('programmatic_edges')) for r in json.load(open('/tmp/blk_$v.json'))]" >> $A 2>&1
done
echo "== end $(date -u +%FT%TZ)" >> $A
cat $A

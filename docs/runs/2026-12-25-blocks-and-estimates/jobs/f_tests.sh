A=$OUT/all.txt
[ -d /tmp/site_F2 ] || { echo "machine was cold" >> $A; exit 1; }
cd /tmp
for v in main F2; do echo "== one_division_error, $v, cuda; date $(date -u +%FT%TZ)" >> $A
  PYTHONPATH=/tmp/site_$v:/tmp/site timeout 60 python /tmp/bx/benchmarks/one_division_error.py --device cuda >> $A 2>&1; done
echo "== CUDA tests, F2, every test with a cuda parameter; date $(date -u +%FT%TZ)" >> $A
export PYTHONPATH=/tmp/site_F2:/tmp/site
WARP_PD_TEST_DEVICES=cuda:0 timeout 170 python -m pytest -q -p no:cacheprovider /tmp/t -k cuda -x 2>&1 | tail -6 >> $A
echo "== end $(date -u +%FT%TZ)" >> $A
cat $A

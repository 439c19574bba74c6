# The scenes on the CPU, e8f30e3 ("ref") and HEAD ("new") alternated, each as its wheel unpacked
# in /tmp/site_VERSION, run from outside the source tree: wall_s and readings of summary.json.
cd /tmp
for r in 1 2; do for v in ref new; do
  for s in "three_point_bending --duration 0.01" "bar" "ice_column_crushing --duration 0.3"; do
    out=$(mktemp -d)
    PYTHONPATH=/tmp/site_$v /work/main/.venv/bin/python -m warp_pd.cli scenario $s --device cpu --quiet --out $out \
      --set output.snapshot_interval_s=0.0 > /dev/null 2>&1
    /work/main/.venv/bin/python -c "import json,sys; d=json.load(open(sys.argv[1])); print(sys.argv[2], 'r'+sys.argv[3], sys.argv[4], {k: d.get(k) for k in ('wall_s','F_max_N','broken_bonds','steps')})" \
      $out/summary.json $v $r "$s"
  done
done; done

cd /tmp
for r in 1 2; do for v in ref head; do
  echo "-- $v round $r ($( [ $v = ref ] && echo 4238d3a || git -C /work/main rev-parse --short HEAD))"
  PYTHONPATH=/tmp/site_$v /work/main/.venv/bin/python -m warp_pd.cli bench --device cpu --sizes 10000 --sizes 100000 --precision float32 --min-time 1 --numpy-max 0 --lammps-max 0 2>&1 | grep -v "^#" | cut -c1-150
done; done

cd /tmp
for r in 1 2 3; do for v in old head; do
  if [ $v = old ]; then PP=/tmp/site_old; else PP=; fi
  echo "-- $v round $r $(date -u +%T)"
  PYTHONPATH=$PP /work/main/.venv/bin/python -m warp_pd.cli bench --device cpu --sizes 1000 --evaluation directed --min-time 2 --numpy-max 0 --lammps-max 0 2>&1 | grep "ice_column " | cut -c1-150
done; done

# The ice case's step on the CPU (bench, G bond updates/s), e8f30e3 ("ref") and HEAD ("new") alternated.
cd /tmp
for r in 1 2 3 4 5; do for v in ref new; do
  printf "%s r%s " $v $r
  PYTHONPATH=/tmp/site_$v /work/main/.venv/bin/python -m warp_pd.cli bench --device cpu --sizes 1000 --precision float32 --min-time 2 --numpy-max 0 --lammps-max 0 2>&1 | grep "ice_column " | awk '{print $14}'
done; done

export PYTHONPATH=/tmp/site
bash .gpu/setup.sh
cp .gpu/scen.py /tmp/scen.py; cp .gpu/others.py /tmp/others.py
A=$OUT/all.txt
{ echo "== main = $(cat .gpu/commit); G = 870ae11 (F2 = 0849d01 + the plastic law in one store); G48 = G at 48 registers; GU3 = G unrolled 3 at 64 registers, blocks of 128; H = a5bd172 (G + r from r0^2 + numerator, the denominator in one FMA); date $(date -u +%FT%TZ)"; nvidia-smi --query-gpu=name,driver_version --format=csv,noheader; } >> $A
rm -rf /tmp/t && cp -r tests /tmp/t
rm -rf /tmp/bx && mkdir /tmp/bx && cp -r tests benchmarks /tmp/bx/
cd /tmp
blocks() { echo "-- $1 blocks $2; date $(date -u +%FT%TZ)" >> $A
  timeout 80 /tmp/pd $1 bench --device cuda --sizes 10000000 --no-ice --precision float32 $2 --min-time 0.5 --numpy-max 0 --lammps-max 0 2>&1 | grep "block-1e+07" | cut -c1-150 >> $A; }
for v in main G H G48 GU3 main G H G48 GU3; do blocks $v "--layout stencil --layout explicit"; done
for r in 1 2; do for v in main H; do
  echo "-- $v ice round $r" >> $A
  timeout 60 /tmp/pd $v bench --device cuda --sizes 1000 --precision float32 --min-time 0.5 --numpy-max 0 --lammps-max 0 2>&1 | grep "ice_column " | cut -c1-150 >> $A
done; done
echo "== base case; date $(date -u +%FT%TZ)" >> $A
timeout 100 python /tmp/scen.py 2 main H >> $A 2>&1
for v in main H; do
  echo "-- $v sheet in motion, 10 layers; date $(date -u +%FT%TZ)" >> $A
  timeout 60 /tmp/pd $v bench --device cuda --sizes 1000 --ice-layers 10 --settle 0.03 --precision float32 --min-time 0.5 --numpy-max 0 --lammps-max 0 2>&1 | grep "ice-10lay" | cut -c1-150 >> $A
done
echo "== beam, bar, crushing; date $(date -u +%FT%TZ)" >> $A
timeout 80 python /tmp/others.py 1 main H >> $A 2>&1
echo "== end $(date -u +%FT%TZ)" >> $A
cat $A

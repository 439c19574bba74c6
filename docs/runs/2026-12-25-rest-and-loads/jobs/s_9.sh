export PYTHONPATH=/tmp/site
bash .gpu/setup.sh
cp .gpu/others.py /tmp/others.py; cp .gpu/scen.py /tmp/scen.py; cp .gpu/gaps.py /tmp/gaps.py
A=$OUT/all.txt
{ echo "== base = 4238d3a; main = $(cat .gpu/commit); date $(date -u +%FT%TZ)"; nvidia-smi --query-gpu=name,driver_version --format=csv,noheader; which nsys ncu; } >> $A 2>&1
cd /tmp
echo "== the beam, the bar, the crushing case (1 s), alternated" >> $A
timeout 260 python /tmp/others.py 2 base main >> $A 2>&1
echo "== sweep bar, whole process" >> $A
for v in base main; do
  s=$(date +%s.%N); timeout 60 /tmp/pd $v sweep bar --grid material.youngs_modulus_Pa=0.89e9,1.2e9 --device cuda --quiet --out /tmp/sw_$v > /tmp/sw_$v.log 2>&1; rc=$?
  e=$(date +%s.%N); echo "sweep $v rc $rc process $(python -c "print(round($e-$s,3))") s" >> $A; tail -3 /tmp/sw_$v.log >> $A
done
echo "== base case" >> $A
timeout 60 python /tmp/scen.py 1 base main >> $A 2>&1
cat $A

export PYTHONPATH=/tmp/site
bash .gpu/setup.sh
cp .gpu/scen.py /tmp/scen.py; cp .gpu/others.py /tmp/others.py
A=$OUT/all.txt
{ echo "== main = $(cat .gpu/commit) (a5bd172's code); OLD = f821448 (before the stencil layout, this step's start); date $(date -u +%FT%TZ)"; nvidia-smi --query-gpu=name,driver_version --format=csv,noheader; } >> $A
cd /tmp
echo "== base case; date $(date -u +%FT%TZ)" >> $A
timeout 150 python /tmp/scen.py 2 OLD main >> $A 2>&1
echo "== beam, bar, crushing; date $(date -u +%FT%TZ)" >> $A
timeout 150 python /tmp/others.py 2 OLD main >> $A 2>&1
for r in 1 2; do for v in OLD main; do echo "-- $v sweep round $r; $(date -u +%FT%TZ)" >> $A; rm -rf /tmp/sw_$v; s=$(date +%s.%N); timeout 90 /tmp/pd $v sweep bar --grid material.youngs_modulus_Pa=0.89e9,1.2e9 --device cuda --out /tmp/sw_$v > /tmp/sw_$v.log 2>&1; rc=$?; e=$(date +%s.%N); echo "process $(python -c "print(round($e-$s,3))") s, rc $rc" >> $A; tail -n 3 /tmp/sw_$v.log >> $A; cut -c1-400 /tmp/sw_$v/sweep.csv 2>/dev/null | head -3 >> $A; done; done
echo "== end $(date -u +%FT%TZ)" >> $A
cat $A

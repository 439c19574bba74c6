# The bond kernel's PTX (sm_90, NVRTC, no GPU) of two versions, compared with register numbers and
# labels normalized: bash ptx_same.sh SITE_A SITE_B (each an unpacked wheel), run outside the tree;
# DUMP names another configurations' ptx_dump.py.
here=$(cd "$(dirname "$0")" && pwd)
for s in "$1" "$2"; do PYTHONPATH=$s ${PYTHON:-python} "${DUMP:-$here/ptx_dump.py}" /tmp/ptx_$(basename $s) || exit 1; done
for f in /tmp/ptx_$(basename $1)_*.ptx; do
  g=${f/ptx_$(basename $1)_/ptx_$(basename $2)_}
  n=$(diff <(sed -E 's/%[a-z]+[0-9]+/%R/g; s/\$L__BB[0-9_]+/L/g' $f) <(sed -E 's/%[a-z]+[0-9]+/%R/g; s/\$L__BB[0-9_]+/L/g' $g) | grep -c '^[<>]')
  echo "$(basename ${f#/tmp/ptx_$(basename $1)_} .ptx): $(wc -l < $f) lines, $n differing after normalizing"
done

# unpack warp (three parts), the project's wheels and tomlkit; /tmp/pd VAR args runs warp-pd of variant VAR
set -e
if [ ! -d /tmp/site/warp ]; then
  mkdir -p /tmp/site && cat /tmp/wp/1 /tmp/wp/2 .wp3/part > /tmp/w.whl && python -m zipfile -e /tmp/w.whl /tmp/site
fi
rm -rf /tmp/site/warp_pd /tmp/site/warp_pd-*
python -m zipfile -e dist/*.whl /tmp/site
cp -r .gpu/tomlkit /tmp/site/ 2>/dev/null || true
for v in .gpu/vars/*/; do
  name=$(basename $v); rm -rf /tmp/site_$name; mkdir -p /tmp/site_$name
  python -m zipfile -e $v/*.whl /tmp/site_$name
done
cat > /tmp/pd <<'EOP'
#!/bin/bash
var=$1; shift
if [ "$var" = main ]; then export PYTHONPATH=/tmp/site; else export PYTHONPATH=/tmp/site_$var:/tmp/site; fi
exec python -m warp_pd.cli "$@"
EOP
chmod +x /tmp/pd

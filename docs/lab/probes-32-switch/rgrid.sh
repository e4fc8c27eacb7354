#!/bin/bash
cd /work/main
for cfg in "0.7 0.6" "0.6 0.6" "0.7 0.3"; do
  set -- $cfg
  for name in more-ls-lowrank more-ls more-rls; do
    for tb in "viapoint 10000" "hole 4000"; do
      set -- $cfg $tb
      [ "$name $1 $2" = "more-rls 0.7 0.3" ] && continue
      SWITCH=$1 MEMORY=$2 PATCH=/tmp/p32/switch.py .venv/bin/python /tmp/p32/marks.py $3 $name 1-10 $4 | sed "s/^/switch=$1 memory=$2 /"
    done
  done
done

#!/bin/bash
cd /work/main
for name in more-kf more-blr-published more-ls-block more-rls-lowrank more-ls-auto more-rls-auto; do
  for tb in "viapoint 10000" "hole 4000"; do
    set -- $tb
    for mem in 0.3 0.6; do
      MEMORY=$mem PATCH=/tmp/p32/switch.py .venv/bin/python /tmp/p32/marks.py $1 $name 1-10 $2 | sed "s/^/memory=$mem /"
    done
  done
done

#!/bin/bash
cd /work/main
for cfg in "0.7 0.3" "0.7 0.6" "0.6 0.3" "0.6 0.6" "0.5 0.3"; do
  set -- $cfg
  for name in more-ls more-ls-lowrank more-rls; do
    for task in sphere-10 ellipsoid-8 rosenbrock-8; do
      SWITCH=$1 MEMORY=$2 PATCH=/tmp/p32/switch.py .venv/bin/python /tmp/p32/tf.py $task $name 100-104 20000 | sed "s/^/switch=$1 memory=$2 /"
    done
  done
done

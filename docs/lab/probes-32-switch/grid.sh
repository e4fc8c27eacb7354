#!/bin/bash
# args: name task insts budget ; loops SWITCH values
cd /work/main
name=$1; task=$2; insts=$3; budget=$4; shift 4
for sw in "$@"; do
  SWITCH=$sw PATCH=/tmp/p32/switch.py .venv/bin/python /tmp/p32/marks.py $task $name $insts $budget | sed "s/^/switch=$sw /"
done

#!/bin/sh
# Run a command and report its wall time, its CPU time and the share of
# the machine's CPU the hypervisor took meanwhile (steal, /proc/stat).
# On this project's shared 2-core machine the steal has ranged from
# nothing to half of the CPU within a day, so a wall time alone does not
# say how fast the code is: compare runs only at similar steal.
#   benches/stolen.sh target/release/froth simulate SCENE --out DIR
set -eu
[ $# -gt 0 ] || { echo "usage: $0 COMMAND [ARGS...]" >&2; exit 2; }
# user nice system idle iowait irq softirq steal, in clock ticks.
read_cpu() { awk '/^cpu /{print $2+$3+$4+$5+$6+$7+$8+$9, $9}' /proc/stat; }
before=$(read_cpu)
start=$(date +%s.%N)
status=0
/usr/bin/time -f "%U %S" -o /tmp/stolen.$$ "$@" || status=$?
end=$(date +%s.%N)
after=$(read_cpu)
cpu=$(tail -1 /tmp/stolen.$$)
rm -f /tmp/stolen.$$
echo "$before $after $start $end $cpu" | awk '{
  total = $3 - $1; steal = $4 - $2; wall = $6 - $5
  printf "wall %.1f s, CPU %.1f s (user %.1f, system %.1f), stolen %.0f%% of the machine'"'"'s CPU\n",
    wall, $7 + $8, $7, $8, (total > 0 ? 100 * steal / total : 0)
}' >&2
exit $status

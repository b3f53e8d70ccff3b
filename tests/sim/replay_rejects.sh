#!/usr/bin/env bash
# A bad file must give exit code 2 and an error naming the file, the line and the problem.
set -uo pipefail
bin="$1"; dir="$2"
printf '# dt=0.05 M_cart=-1\nstep,action,x,xdot,theta,thetadot\n0,0,0,0,0,0\n' > "$dir/bad_mass.csv"
printf '# dt=0.05 bogus=3\nstep,action,x,xdot,theta,thetadot\n0,0,0,0,0,0\n' > "$dir/bad_name.csv"
printf '# dt=0.05\nstep,action,x,xdot,theta,thetadot\n0,0,0,0,0,0\n1,7,0,0,0,0\n' > "$dir/bad_action.csv"
check() {  # file, expected text
  out=$("$bin" replay "$dir/$1" -o /dev/null 2>&1); rc=$?
  [ "$rc" -eq 2 ] || { echo "$1: exit $rc, expected 2"; exit 1; }
  grep -q -- "$2" <<<"$out" || { echo "$1: message '$out' lacks '$2'"; exit 1; }
}
check bad_mass.csv "M_cart"
check bad_name.csv "bogus"
check bad_action.csv "bad_action.csv:4"
echo ok

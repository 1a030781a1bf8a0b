#!/usr/bin/env bash
# Runs the standard DEM scene (shared/notes/bench-scene.md) in thixodem, LAMMPS and LIGGGHTS
# side by side, in one go, on 1 and 2 workers, and prints particle-steps/s and the ratios.
# All three start from the SAME packing: `thixodem bench dem --write-lammps-data` writes it as a
# data file that both peer decks read. Only the stepping loop is timed everywhere (LAMMPS /
# LIGGGHTS "Loop time", thixodem's wall_s). Workers: OpenMP threads for thixodem (--threads),
# MPI ranks for the peers (mpirun -np 2, with `processors * * 1` in the decks).
# Everything runs in a temporary directory (removed at the end): no log file lands in the repo.
#
#   bench/peers/run_peers.sh [--thixodem PATH] [--steps N] [--scene settle|rotor|both]
#                            [--workers "1 2"] [--repeats R] [--one-worker-cpu CPU]
#   bench/peers/run_peers.sh --median X [X ...]   (prints the median this script uses, exits)
#
# Defaults: the thixodem of build/ (or $THIXODEM), 20000 steps, both scenes, 1 and 2 workers,
# 1 repeat (with R > 1 each figure is the median of R runs: of an even count, the mean of the
# middle two). The machine is noisy (±15 % between runs, bench-scene.md): only ratios measured
# in one run count; keep `uptime` < 1.5.
# --one-worker-cpu CPU runs every code's one-worker runs on that CPU (taskset): on a guest
# whose virtual CPUs are not equally fast (bench/RESULTS.md) the kernel otherwise puts each
# run on either, and the one-worker ratio measures the placement as much as the codes.
set -euo pipefail

here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
repo="$(cd "$here/../.." && pwd)"
thixodem="${THIXODEM:-$repo/build/app/thixodem}"
steps=20000
scenes="settle rotor"
workers="1 2"
repeats=1
one_cpu=""
py=/usr/bin/python3
median() {
  "$py" -c 'import sys
v = sorted(float(x) for x in sys.argv[1:] if x != "nan")
n = len(v)
print("nan" if n == 0 else v[n // 2] if n % 2 else 0.5 * (v[n // 2 - 1] + v[n // 2]))' "$@"
}
while [[ $# -gt 0 ]]; do
  case "$1" in
    --thixodem) thixodem="$2"; shift 2 ;;
    --steps) steps="$2"; shift 2 ;;
    --scene) [[ "$2" == both ]] && scenes="settle rotor" || scenes="$2"; shift 2 ;;
    --workers) workers="$2"; shift 2 ;;
    --repeats) repeats="$2"; shift 2 ;;
    --one-worker-cpu) one_cpu="$2"; shift 2 ;;
    --median) shift; median "$@"; exit 0 ;;
    -h|--help) sed -n '2,/^set -euo/p' "$0" | sed '$d'; exit 0 ;;
    *) echo "run_peers.sh: unknown option $1" >&2; exit 2 ;;
  esac
done
[[ -x "$thixodem" ]] || { echo "run_peers.sh: no thixodem executable at $thixodem (--thixodem PATH)" >&2; exit 2; }
thixodem="$(cd "$(dirname "$thixodem")" && pwd)/$(basename "$thixodem")"
if [[ -n "$one_cpu" ]]; then
  command -v taskset >/dev/null || { echo "run_peers.sh: --one-worker-cpu needs taskset (util-linux)" >&2; exit 2; }
  taskset -c "$one_cpu" true 2>/dev/null || { echo "run_peers.sh: --one-worker-cpu $one_cpu: not a CPU this process may use" >&2; exit 2; }
fi
# the command prefix of a run with $1 workers
placement() { if [[ "$1" -eq 1 && -n "$one_cpu" ]]; then echo "taskset -c $one_cpu"; fi; }
lmp_bin="$(command -v lmp || true)"
lig_bin="$(command -v liggghts || true)"
[[ -n "$lmp_bin" ]] || echo "run_peers.sh: lmp not found (Debian package lammps): LAMMPS column skipped" >&2
[[ -n "$lig_bin" ]] || echo "run_peers.sh: liggghts not found (Debian package liggghts): LIGGGHTS column skipped" >&2

work="$(mktemp -d "${TMPDIR:-/tmp}/thixodem_peers.XXXXXX")"
trap 'rm -rf "$work"' EXIT
cd "$work"
cp "$here/lammps.in" "$here/liggghts.in" .
"$thixodem" bench dem --write-lammps-data packing.data >/dev/null

# The rotor for LIGGGHTS (its primitive walls cannot rotate): a closed cylinder r = 10 mm,
# z = 5..160 mm as an ASCII STL, 32 sectors × 31 rings of 5 mm plus the two end discs.
awk 'BEGIN {
  pi = atan2(0, -1); R = 0.010; z0 = 0.005; z1 = 0.160; ns = 32; nz = 31;
  print "solid rotor";
  for (k = 0; k < ns; k++) {
    a0 = 2*pi*k/ns; a1 = 2*pi*(k+1)/ns;
    x0 = R*cos(a0); y0 = R*sin(a0); x1 = R*cos(a1); y1 = R*sin(a1);
    for (j = 0; j < nz; j++) {
      za = z0 + (z1-z0)*j/nz; zb = z0 + (z1-z0)*(j+1)/nz;
      tri(x0,y0,za, x1,y1,za, x1,y1,zb); tri(x0,y0,za, x1,y1,zb, x0,y0,zb);
    }
    tri(0,0,z0, x1,y1,z0, x0,y0,z0); tri(0,0,z1, x0,y0,z1, x1,y1,z1);
  }
  print "endsolid rotor";
}
function tri(ax,ay,az, bx,by,bz, cx,cy,cz,   ux,uy,uz,vx,vy,vz,nx,ny,nz,l) {
  ux=bx-ax; uy=by-ay; uz=bz-az; vx=cx-ax; vy=cy-ay; vz=cz-az;
  nx=uy*vz-uz*vy; ny=uz*vx-ux*vz; nz=ux*vy-uy*vx; l=sqrt(nx*nx+ny*ny+nz*nz);
  printf "facet normal %.9g %.9g %.9g\n outer loop\n", nx/l, ny/l, nz/l;
  printf "  vertex %.9g %.9g %.9g\n  vertex %.9g %.9g %.9g\n  vertex %.9g %.9g %.9g\n", ax,ay,az, bx,by,bz, cx,cy,cz;
  print " endloop\nendfacet";
}' > rotor.stl


# particle-steps/s of thixodem (stepping loop), the top particle centre in mm, the rotor torque
# about z at t = 1 s in N m (nan without a rotor or with fewer than 10000 steps)
run_ours() {  # scene workers -> "pps top_z_mm torque"
  local out
  out="$(OMP_NUM_THREADS="$2" $(placement "$2") "$thixodem" bench dem --json --scene "$1" --threads "$2" --balance measured --steps "$steps")"
  "$py" -c 'import json,sys; j=json.loads(sys.argv[1]); print(j["particle_steps_per_s"], j["top_z_mm"], j.get("rotor_torque_z_at_1s_Nm", float("nan")))' "$out"
}

# LAMMPS / LIGGGHTS: "Loop time of T on P procs for N steps with M atoms" (two runs, split at
# t = 1 s for the rotor torque) -> M*sum(N)/sum(T)
run_peer() {  # binary deck scene workers -> "pps top_z_mm torque"
  local bin="$1" deck="$2" rotor=0 log
  [[ "$3" == rotor ]] && rotor=1
  local cmd=("$bin" -in "$deck" -var data packing.data -var steps "$steps" -var rotor "$rotor" -log none)
  if [[ "$4" -gt 1 ]]; then
    log="$(OMP_NUM_THREADS=1 mpirun -np "$4" --allow-run-as-root --oversubscribe "${cmd[@]}" 2>&1)" || { echo "nan nan nan"; echo "$log" | tail -5 >&2; return; }
  else
    log="$(OMP_NUM_THREADS=1 $(placement 1) "${cmd[@]}" 2>&1)" || { echo "nan nan nan"; echo "$log" | tail -5 >&2; return; }
  fi
  "$py" -c '
import re, sys
log = sys.argv[1]
loops = re.findall(r"Loop time of ([0-9.eE+-]+) on (\d+) procs for (\d+) steps with (\d+) atoms", log)
z = re.search(r"PEER_TOP_Z_M ([0-9.eE+-]+)", log)
tq = re.search(r"PEER_ROTOR_TORQUE_Z_NM ([0-9.eE+-]+)", log)
if not loops: print("nan nan nan"); sys.exit()
t = sum(float(l[0]) for l in loops); n = sum(int(l[2]) for l in loops); atoms = int(loops[-1][3])
nan = float("nan")
print(atoms * n / t, 1e3 * float(z.group(1)) if z else nan, float(tq.group(1)) if tq and n >= 10000 else nan)' "$log"
}

echo "DEM benchmark, $steps steps, same packing everywhere; machine: $(nproc) cores, load $(cut -d' ' -f1-3 /proc/loadavg)"
awk '{ exit !($1 >= 1.5) }' /proc/loadavg && echo "warning: load average >= 1.5: other work competes for the cores, the figures are not comparable with quiet runs" >&2
echo "thixodem: $("$thixodem" --version); threads bound to CPUs when they fill them (the default), thread balance measured (the fastest on unequal cores; the default is cost)"
[[ -n "$one_cpu" ]] && echo "one-worker runs of every code on CPU $one_cpu (taskset)"
echo "particle-steps/s of the stepping loop; x = thixodem / peer; top z = top particle centre at the end;"
echo "T(1 s) = torque on the rotor about z at t = 1 s (N m), thixodem / LAMMPS / LIGGGHTS"
printf "%-7s %-7s %12s %12s %12s %9s %10s   %-26s %s\n" scene workers thixodem LAMMPS LIGGGHTS "x LAMMPS" "x LIGGGHTS" "top z [mm]" "T(1 s) [N m]"
for scene in $scenes; do
  for w in $workers; do
    ours=(); lam=(); lig=(); zo=nan; zl=nan; zg=nan; to=nan; tl=nan; tg=nan
    for ((r = 0; r < repeats; r++)); do
      read -r p z q < <(run_ours "$scene" "$w"); ours+=("$p"); zo="$z"; to="$q"
      if [[ -n "$lmp_bin" ]]; then read -r p z q < <(run_peer "$lmp_bin" lammps.in "$scene" "$w"); lam+=("$p"); zl="$z"; tl="$q"; fi
      if [[ -n "$lig_bin" ]]; then read -r p z q < <(run_peer "$lig_bin" liggghts.in "$scene" "$w"); lig+=("$p"); zg="$z"; tg="$q"; fi
    done
    o="$(median "${ours[@]}")"; l="$(median "${lam[@]:-nan}")"; g="$(median "${lig[@]:-nan}")"
    # with repeats: the median of the per-round ratios too (a slow spell of the machine that
    # lasts a round then hits ours and the peer's run of that round alike)
    if ((repeats > 1)) && [[ -n "$lmp_bin" ]]; then
      rl=(); for ((r = 0; r < repeats; r++)); do rl+=("$("$py" -c 'import sys; print(float(sys.argv[1])/float(sys.argv[2]))' "${ours[$r]}" "${lam[$r]}")"); done
      echo "  $scene/$w: per-round x LAMMPS ${rl[*]} -> median $(median "${rl[@]}")" >&2
    fi
    "$py" -c '
import sys
sc, w, o, l, g, zo, zl, zg, to, tl, tg = sys.argv[1:]
o, l, g = float(o), float(l), float(g)
r = lambda a, b: "%.2f" % (a / b) if b == b and b > 0 else "-"
f = lambda x: "%.3e" % x if x == x else "-"
z = lambda x: "%.2f" % float(x) if float(x) == float(x) else "-"
q = lambda x: "%.2e" % float(x) if float(x) == float(x) else "-"
print("%-7s %-7s %12s %12s %12s %9s %10s   %-26s %s" % (sc, w, f(o), f(l), f(g), r(o, l), r(o, g),
      " / ".join(map(z, (zo, zl, zg))), " / ".join(map(q, (to, tl, tg)))))' \
      "$scene" "$w" "$o" "$l" "$g" "$zo" "$zl" "$zg" "$to" "$tl" "$tg"
  done
done

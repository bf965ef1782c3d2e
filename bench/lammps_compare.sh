#!/usr/bin/env bash
# foamjam against LAMMPS on the same packing, same machine, same run.
#
#   bash bench/lammps_compare.sh [N ...]      (default: 1000 100000)
#
# Installs Debian's lammps (20220106) if `lmp` is missing, prepares each
# packing with foamjam (build/bench/lammps_packing: phi = 0.95, w = 0.75,
# aspect 3, walls of fixed bubbles, periodic x), writes it as a LAMMPS data
# file, and times
#   foamjam: the paper's full model (repulsion, hard attraction alpha = 1,
#            contact + extended viscosity, drive), crank_nicolson_pc, two
#            force evaluations a step, 1 and 2 OpenMP threads;
#   LAMMPS:  pair_style gran/hooke (constant normal stiffness Kn = F0/(2<R>),
#            normal damping gamma_n = b/m_eff, no tangential force, no
#            attraction, no extended viscosity), velocity Verlet
#            (nve/sphere disc), one force evaluation a step, the same drive
#            on the inlet (fix addforce in a region), walls not integrated,
#            wall-wall pairs excluded; 1 and 2 MPI ranks (Debian's lammps has
#            no OPENMP package, so MPI is its way to use two cores).
# Both step the prepared packing for the same number of steps with the same
# dt = 0.01 and skin 0.5, with no output; each time is the best of 5 runs,
# the two codes' runs alternating (foamjam, LAMMPS, foamjam, ...) so that a
# slow spell of this shared machine falls on both, and both bound to cores
# the same way (thread or rank k on core k).
# What differs from the bubble
# model: gran/hooke's stiffness is one constant (the bubble model's k_r =
# F0/(R_i + R_j) varies per pair), its damping acts on the normal relative
# velocity only (the bubble model damps the whole relative velocity), and
# it has neither attraction nor the extended viscosity beyond contact.
# Writes bench/results/lammps.csv and prints the table with the ratios.
#
# Then the end-to-end row (N = 1000 only, one core): `foamjam run
# sweeps/scenes/paper.json` as a user runs it (its default observables and
# frames, written to an HDF5 file), the preparation excluded by differencing
# two lengths (--steps 2000 and 12000; best of 5 each, alternating), per
# step against LAMMPS's one-rank rate at N = 1000 from the table.
# Writes bench/results/lammps_end_to_end.csv.
set -euo pipefail
cd "$(dirname "$0")/.."
sizes=("$@")
[[ ${#sizes[@]} -eq 0 ]] && sizes=(1000 100000)
if ! command -v lmp >/dev/null; then
  echo "installing Debian's lammps ..."
  SUDO=""; [[ $(id -u) -ne 0 ]] && SUDO=sudo
  $SUDO apt-get install -y -q lammps >/dev/null
fi
[[ -x build/bench/lammps_packing ]] || { echo "build first: bash scripts/setup.sh (build/bench/lammps_packing is missing)" >&2; exit 2; }
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
[[ -n "${KEEP_LAMMPS_WORK:-}" ]] && trap 'echo "work dir kept: $work"' EXIT
mkdir -p bench/results
csv=bench/results/lammps.csv.tmp
echo "N,atoms,steps,threads,foamjam_s,lammps_s,foamjam_atom_steps_per_s,lammps_atom_steps_per_s,ratio_per_step,ratio_per_force_evaluation" >"$csv"
printf "%8s %7s %6s %3s %14s %14s %10s %12s\n" N atoms steps thr "foamjam a-s/s" "LAMMPS a-s/s" "ratio/step" "ratio/eval"
for N in "${sizes[@]}"; do
  steps=$(( N >= 100000 ? 200 : 2000 ))
  data="$work/packing_$N.data"
  # foamjam's side runs as a coprocess: it prepares the packing, writes the
  # data file and its numbers, then times one run per thread count it reads.
  # Bound to cores as mpirun binds LAMMPS's ranks by default (rank k to
  # core k: `mpirun --report-bindings`): on this VM one vCPU can run 30 %
  # slower than the other for minutes, and an unbound thread landed on it.
  coproc FJ { OMP_PROC_BIND=true OMP_PLACES=cores build/bench/lammps_packing "$N" "$steps" "$data"; }
  : >"$work/fj_$N.txt"
  while read -r k v <&"${FJ[0]}"; do
    [[ $k == ready ]] && break
    echo "$k $v" >>"$work/fj_$N.txt"
  done
  [[ ${k:-} == ready ]] || { echo "lammps_packing failed" >&2; exit 3; }
  get() { awk -v k="$1" '$1 == k {print $2}' "$work/fj_$N.txt"; }
  atoms=$(get atoms); H=$(get H); Fp=$(get F_p); m=$(get mass); dt=$(get dt); skin=$(get skin)
  # gran/hooke: F_n = Kn delta - m_eff gamma_n v_n; Kn = F0/(2 <R>) = 0.5, m_eff = m/2.
  gamma_n=$(awk -v m="$m" 'BEGIN {print 1.0 / (m / 2)}')
  cat >"$work/in_$N.lmp" <<EOF
units lj
dimension 2
boundary p f p
atom_style sphere
comm_modify vel yes
read_data $data
pair_style gran/hooke 0.5 0.0 $gamma_n 0.0 0.0 0
pair_coeff * *
neighbor $skin bin
neigh_modify delay 0 every 1 check yes exclude type 2 2
group mobile type 1
region inlet block 0 $H INF INF INF INF units box
fix 1 mobile nve/sphere disc
fix 2 mobile addforce $Fp 0.0 0.0 region inlet
fix 3 all enforce2d
timestep $dt
thermo $steps
run $steps
EOF
  min() { awk -v a="$1" -v b="$2" 'BEGIN { print (a == "" || b + 0 < a + 0) ? b : a }'; }
  for thr in 1 2; do
    fj=""
    lt=""
    for rep in 1 2 3 4 5; do
      echo "$thr" >&"${FJ[1]}"
      read -r key t <&"${FJ[0]}" && [[ $key == seconds ]] || { echo "lammps_packing failed" >&2; exit 3; }
      fj=$(min "$fj" "$t")
      (cd "$work" && mpirun --allow-run-as-root --oversubscribe -np "$thr" lmp -in "in_$N.lmp" -log "log_${N}_$thr.lammps" -screen none) \
        || { echo "lammps failed; see its log:" >&2; tail -20 "$work/log_${N}_$thr.lammps" >&2; exit 3; }
      t=$(awk '/^Loop time of/ {print $4}' "$work/log_${N}_$thr.lammps")
      lt=$(min "$lt" "$t")
    done
    # foamjam's rate counts every bubble (mobile and wall) like LAMMPS's atoms.
    line=$(awk -v a="$atoms" -v s="$steps" -v f="$fj" -v l="$lt" 'BEGIN {
      rf = a * s / f; rl = a * s / l; printf "%.6g,%.6g,%.6g,%.6g,%.4g,%.4g", f, l, rf, rl, rf / rl, 2 * rf / rl }')
    echo "$N,$atoms,$steps,$thr,$line" >>"$csv"
    IFS=, read -r f l rf rl r1 r2 <<<"$line"
    [[ $N -eq 1000 && $thr -eq 1 ]] && lammps_1000=$rl
    printf "%8s %7s %6s %3s %14.4g %14.4g %10.3g %12.3g\n" "$N" "$atoms" "$steps" "$thr" "$rf" "$rl" "$r1" "$r2"
  done
  exec {FJ[1]}>&-  # end of input: lammps_packing exits
  wait "$FJ_PID" || { echo "lammps_packing failed" >&2; exit 3; }
done
mv "$csv" bench/results/lammps.csv
echo "wrote bench/results/lammps.csv"

if [[ -n "${lammps_1000:-}" ]]; then
  scene=sweeps/scenes/paper.json
  atoms=$(build/foamjam validate "$scene" | awk '/bubbles:/ {print $2 + $4}')
  short=2000 long=12000
  run_s() {  # wall seconds of one `foamjam run` of $1 steps on core 0
    local t0 t1
    rm -f "$work/e2e.h5"
    t0=$(date +%s.%N)
    OMP_PROC_BIND=true OMP_PLACES=cores taskset -c 0 build/foamjam run "$scene" -o "$work/e2e.h5" --steps "$1" --threads 1 -q 2>/dev/null
    t1=$(date +%s.%N)
    awk -v a="$t0" -v b="$t1" 'BEGIN {print b - a}'
  }
  ts="" tl=""
  for rep in 1 2 3 4 5; do
    ts=$(min "$ts" "$(run_s $short)")
    tl=$(min "$tl" "$(run_s $long)")
  done
  line=$(awk -v a="$atoms" -v s="$short" -v l="$long" -v ts="$ts" -v tl="$tl" -v r="$lammps_1000" 'BEGIN {
    rate = a * (l - s) / (tl - ts); printf "%.6g,%.6g,%.6g,%.4g", ts, tl, rate, rate / r }')
  IFS=, read -r a b rate ratio <<<"$line"
  echo "scene,atoms,steps_short,steps_long,foamjam_run_s_short,foamjam_run_s_long,foamjam_atom_steps_per_s,lammps_atom_steps_per_s,ratio_per_step" \
    >bench/results/lammps_end_to_end.csv
  echo "$scene,$atoms,$short,$long,$line" | awk -F, -v r="$lammps_1000" 'BEGIN {OFS=","} {print $1,$2,$3,$4,$5,$6,$7,r,$8}' \
    >>bench/results/lammps_end_to_end.csv
  printf "end to end, one core: foamjam run %s: %.4g atom-steps/s (runs of %s and %s steps: %.3g s, %.3g s); LAMMPS %.4g; ratio per step %.3g\n" \
    "$scene" "$rate" "$short" "$long" "$a" "$b" "$lammps_1000" "$ratio"
  echo "wrote bench/results/lammps_end_to_end.csv"
fi

# Shared by the whole-program benchmarks of bench/engine (sourced, not run).

# preset_attempts ILGM PRESET -> the preset's own MAXBABBLE (exits if there is none)
preset_attempts() {
  local n
  n=$("$1" presets --preset "$2" | awk '$1 == "MAXBABBLE" {print $2}')
  [[ $n =~ ^[0-9]+$ ]] || { echo "$(basename "$0"): no MAXBABBLE for preset '$2'" >&2; exit 2; }
  echo "$n"
}

# bench_sweep FILE PRESET REPLICATES ENABLED RECORD_ATTEMPTS MAXBABBLE: the benchmark sweep,
# REPLICATES runs of PRESET at MAXBABBLE with snapshot_every = MAXBABBLE / 10 (every preset's
# own at its own MAXBABBLE), output ENABLED (true/false), the per-attempt table RECORD_ATTEMPTS.
bench_sweep() {
  cat > "$1" <<TOML
name = "bench"
base = "$2"
master_seed = 1
[set]
MAXBABBLE = $6
snapshot_every = $(( $6 / 10 ))
record_attempts = $5
[seeds]
replicates = $3
[output]
enabled = $4
TOML
}

# median: of the numbers on standard input, one per line
median() { sort -g | awk '{a[NR]=$1} END {print (NR%2 ? a[(NR+1)/2] : (a[NR/2]+a[NR/2+1])/2)}'; }
# med X...: the median of the arguments
med() { printf '%s\n' "$@" | median; }

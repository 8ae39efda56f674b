#!/usr/bin/env bash
# A campaign on a real Slurm cluster of one node, brought up on this machine from Debian's
# packages (munge, slurmctld, slurmd): a 4-task array of deploy/slurm/campaign-array.sbatch
# runs a small sweep, one task is requeued while it runs (`scontrol requeue`, as preemption
# does), the merge job joins the parts once the array is done, and the merged rows must equal
# a run of the same sweep on this machine alone, no trial lost or run twice.
#
#   bash tests/scripts/slurm_campaign.sh            # the check (about 3 minutes)
#   bash tests/scripts/slurm_campaign.sh --linear   # and the sharding's speed-up: one part
#                                                   # against two on two CPUs (about 5 more)
#
# Needs root (it installs the packages and starts the daemons) and a release build
# (`cargo build --release`). The daemons it starts are stopped when it ends.
set -euo pipefail
cd "$(dirname "$0")/../.."
repo=$PWD
disasm="$repo/target/release/disasm"
linear=false
[ "${1:-}" = "--linear" ] && linear=true

fail() { echo "slurm_campaign: FAILED: $*" >&2; exit 1; }
[ -x "$disasm" ] || fail "no $disasm: cargo build --release first"
[ "$(id -u)" -eq 0 ] || fail "needs root, to start munged, slurmctld and slurmd"

if ! command -v slurmctld >/dev/null || ! command -v munged >/dev/null; then
    apt-get update -qq
    DEBIAN_FRONTEND=noninteractive apt-get install -y -qq munge slurmctld slurmd slurm-client >/dev/null
fi

work=$(mktemp -d /tmp/slurm-campaign.XXXXXX)
started_munge=false
cleanup() {
    [ -n "${SLURM_CONF:-}" ] && scancel --quiet --user root 2>/dev/null || true
    pkill -f "slurmd -N localhost -f $work" 2>/dev/null || true
    pkill -f "slurmctld -f $work" 2>/dev/null || true
    $started_munge && pkill -x munged 2>/dev/null || true
}
trap cleanup EXIT

# munge: one key, its daemon as the munge user (a munged already running is used as it is).
if ! pgrep -x munged >/dev/null; then
    [ -f /etc/munge/munge.key ] || mungekey -c
    mkdir -p /run/munge /var/log/munge /var/lib/munge
    chown -R munge:munge /etc/munge /run/munge /var/log/munge /var/lib/munge
    runuser -u munge -- munged
    started_munge=true
fi

# One node of this machine's CPUs, state and logs in the scratch folder.
cpus=$(nproc)
mkdir -p "$work/state" "$work/spool" "$work/log"
cat >"$work/slurm.conf" <<EOF
ClusterName=campaign
SlurmctldHost=localhost
AuthType=auth/munge
SlurmUser=root
ProctrackType=proctrack/linuxproc
TaskPlugin=task/affinity
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
SelectType=select/cons_tres
SelectTypeParameters=CR_Core
StateSaveLocation=$work/state
SlurmdSpoolDir=$work/spool
SlurmctldPidFile=$work/slurmctld.pid
SlurmdPidFile=$work/slurmd.pid
SlurmctldLogFile=$work/log/slurmctld.log
SlurmdLogFile=$work/log/slurmd.log
ReturnToService=2
MinJobAge=600
NodeName=localhost CPUs=$cpus RealMemory=4000
PartitionName=campaign Nodes=localhost Default=YES MaxTime=INFINITE State=UP
EOF
export SLURM_CONF="$work/slurm.conf"
slurmctld -f "$work/slurm.conf"
slurmd -N localhost -f "$work/slurm.conf"
for _ in $(seq 60); do
    sinfo -h -o '%T' 2>/dev/null | grep -qx idle && break
    sleep 1
done
sinfo -h -o '%T' | grep -qx idle || { tail -20 "$work/log/"*; fail "the node did not come up idle"; }
echo "slurm_campaign: one-node cluster up ($cpus CPUs)"

# The sweep: the classic method at 0 and 5 mm, 8 trials a point (16 episodes, some failing,
# so kept logs come along too).
sweep=(trials --method classic --sigma-mm 0,5 --trials 8 --seed 20)
campaign="$work/campaign"
export DISASM="$disasm"
cd "$work"
job=$(sbatch --parsable --array=1-4 --cpus-per-task=1 \
    "$repo/deploy/slurm/campaign-array.sbatch" "$campaign" "${sweep[@]}")
merge=$(sbatch --parsable --dependency="afterok:$job" --kill-on-invalid-dep=yes \
    "$repo/deploy/slurm/merge.sbatch" "$campaign")
echo "slurm_campaign: array $job, merge $merge"

# Requeue task 1 once it has finished a trial and while it runs the next.
requeued=false
for _ in $(seq 300); do
    rows=0
    [ -f "$campaign/part-1/trials.csv" ] && rows=$(($(wc -l <"$campaign/part-1/trials.csv") - 1))
    if [ "$rows" -ge 1 ] && squeue -h -j "${job}_1" -o '%T' 2>/dev/null | grep -qx RUNNING; then
        scontrol requeue "${job}_1"
        requeued=true
        echo "slurm_campaign: task 1 requeued with $rows of its trials done"
        break
    fi
    sleep 0.5
done
$requeued || fail "task 1 never ran long enough to be requeued"

# The merge job runs once every task is done; wait for it (bounded).
for _ in $(seq 600); do
    [ -z "$(squeue -h -j "$job,$merge" 2>/dev/null)" ] && break
    sleep 1
done
[ -z "$(squeue -h -j "$job,$merge")" ] || { squeue; fail "the campaign did not end in 10 minutes"; }
state=$(scontrol show job "$merge" | grep -o 'JobState=[A-Z]*' | head -1)
[ "$state" = "JobState=COMPLETED" ] || { cat "$work"/disasm-*.out; fail "merge job: $state"; }

out1=$(ls "$work"/disasm-campaign-"${job}"_1.out)
grep -q "restart 1" "$out1" || { cat "$out1"; fail "task 1 did not run again after its requeue"; }
grep -q "done by an earlier run" "$out1" || { cat "$out1"; fail "task 1's second run did not resume"; }

# The same sweep on this machine alone.
"$disasm" "${sweep[@]}" --jobs "$cpus" --out "$work/single" >"$work/single.log" 2>&1 ||
    { tail -20 "$work/single.log"; fail "the single-machine run failed"; }

python3 - "$campaign" "$work/single" <<'EOF'
import csv, json, sys
from pathlib import Path
campaign, single = Path(sys.argv[1]), Path(sys.argv[2])
def rows(path):
    with open(path, newline="") as f:
        return [{k: v for k, v in r.items() if k != "wall_s"} for r in csv.DictReader(f)]
merged, alone = rows(campaign / "merged/trials.csv"), rows(single / "trials.csv")
assert len(alone) == 16, len(alone)
assert merged == alone, "merged rows differ from the single machine's"
# Each part ran its own trials once: no row twice in any part's journal, none in two parts.
seen = {}
for part in sorted(campaign.glob("part-*")):
    for r in rows(part / "trials.csv"):
        key = (r["sigma_mm"], r["seed"])
        assert key not in seen, f"{key} in {seen.get(key)} and {part.name}"
        seen[key] = part.name
assert len(seen) == 16, len(seen)
points = lambda d: json.loads((d / "summary.json").read_text())["points"]
assert points(campaign / "merged") == points(single), "summary.json points differ"
print(f"slurm_campaign: merged {len(merged)} rows equal the single machine's; "
      f"{len(seen)} trials, each in one part once")
EOF

if $linear; then
    # One part of a larger sweep on one CPU, then two parts side by side on two.
    big=(trials --method neurosymbolic --sigma-mm 2 --trials 24 --seed 100)
    t0=$(date +%s.%N)
    j1=$(sbatch --parsable --wait --array=1-1 --cpus-per-task=1 \
        "$repo/deploy/slurm/campaign-array.sbatch" "$work/one" "${big[@]}")
    t1=$(date +%s.%N)
    j2=$(sbatch --parsable --wait --array=1-2 --cpus-per-task=1 \
        "$repo/deploy/slurm/campaign-array.sbatch" "$work/two" "${big[@]}")
    t2=$(date +%s.%N)
    # The parts' own wall times (summary.json, the command's start to its end): the campaign
    # is as long as its longest part. The sbatch round trips, which include the scheduler's
    # latency, are printed beside them.
    python3 - "$work" "$t0" "$t1" "$t2" <<'EOF'
import json, sys
from pathlib import Path
work = Path(sys.argv[1])
t0, t1, t2 = map(float, sys.argv[2:5])
wall = lambda d: json.loads((d / "summary.json").read_text())["wall_s"]
one = wall(work / "one/part-1")
two = max(wall(p) for p in (work / "two").glob("part-*"))
print(f"slurm_campaign: 24 episodes as 1 part on 1 CPU {one:.1f} s, as 2 parts on 2 CPUs "
      f"{two:.1f} s (the longer part): {100 * two / one:.0f} % (goal: at most 55 %); "
      f"sbatch --wait round trips {t1 - t0:.1f} s and {t2 - t1:.1f} s")
EOF
    : "$j1" "$j2"
fi
echo "slurm_campaign: passed"

#!/usr/bin/env bash
# End-to-end test of the Slurm path on a one-node Slurm cluster on this host.
#
# Usage: scripts/slurm/test-slurm.sh [--keep-cluster] [--skip-clean-run] [--tables-only]
#
#   --keep-cluster    leave the cluster running at the end.
#   --skip-clean-run  no separate uninterrupted Slurm run (step 3): the resumed
#                     fault run alone is compared with the local run.
#   --tables-only     build only results/tables/{train,eval}.parquet (and what
#                     they need) instead of the whole smoke DAG, in every run.
#   --quick           both of the above: what fits CI's time budget. With
#                     --reference, the fault run (step 4) also starts from a copy
#                     of the reference run that has forgotten one job, the first
#                     task's first main variant (its training of every seed, its
#                     task's evaluation, every aggregate: the kill-and-resume
#                     test's cut), so Slurm trains, evaluates and aggregates that
#                     instead of the whole study again.
#   --reference DIR   skip the local run (step 2) and compare with the tables
#                     of an earlier local run of the same config in DIR (a
#                     workflow directory with results/tables/ and Snakemake's
#                     .snakemake/metadata), e.g. the checkout after `make smoke`.
#
#   1. scripts/slurm/cluster.sh up (installs slurm-wlm + munge when missing).
#   2. Local reference:  snakemake --workflow-profile workflow/profiles/default
#                        --cores 2 --configfile config/smoke.yaml
#   3. Slurm run:        snakemake --workflow-profile workflow/profiles/slurm
#                        --configfile config/smoke.yaml
#      and proof that every job went through sbatch/slurmd: each submission
#      Snakemake reports has a COMPLETED record with the run's id in Slurm's
#      job completion log.
#   4. Fault run: the same Slurm command (with --retries 0, so that Snakemake
#      does not resubmit by itself), scancel of one running train job, the
#      run ends with an error; the same command again completes the DAG.
#   5. train and eval tables of 3 and 4 value-identical to the local run
#      (python -m swarmscale.compare; wall-clock columns and provenance
#      metadata ignored).
#   6. scripts/slurm/cluster.sh down (unless --keep-cluster).
#
# Each run works on its own copy of one snapshot of the checkout (taken at the
# start, package included) under $SWARMSCALE_TEST_DIR (default: a fresh
# mktemp dir), so the repository's results/ is untouched.
# Environment: SWARMSCALE_TEST_DIR, SWARMSCALE_TEST_CONFIG (config/smoke.yaml),
# SWARMSCALE_TEST_TIMEOUT (seconds to wait for a running train job, 900),
# SWARMSCALE_TEST_CANCEL_AFTER (seconds a train job has run when it is
# cancelled, 8: past the job's Snakemake start-up, inside the training),
# SWARMSCALE_TEST_POLL (seconds from a submission, or from a status poll that saw
# a job end, to the next squeue poll: 2; the profile's 10 suits a real cluster, but
# here a job takes seconds to a minute and is seen done only at the next poll),
# SWARMSCALE_SLURM_DIR (cluster state dir, as for cluster.sh).
set -euo pipefail

REPO="$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)"
CLUSTER="$REPO/scripts/slurm/cluster.sh"
CONFIGFILE="${SWARMSCALE_TEST_CONFIG:-config/smoke.yaml}"
WAIT_TIMEOUT="${SWARMSCALE_TEST_TIMEOUT:-900}"
CANCEL_AFTER="${SWARMSCALE_TEST_CANCEL_AFTER:-8}"
POLL="${SWARMSCALE_TEST_POLL:-2}"
STATE_DIR="${SWARMSCALE_SLURM_DIR:-/var/lib/swarmscale-slurm}"
JOBCOMP="$STATE_DIR/log/jobcomp.log"
SLURM_PROFILE=workflow/profiles/slurm
LOCAL_PROFILE=workflow/profiles/default
KEEP_CLUSTER=0
SKIP_CLEAN=0
FROM_REFERENCE=0
TARGETS=()
REFERENCE=""
FAULT_PID=""

while (($#)); do
    arg="$1"
    shift
    case "$arg" in
        --reference)
            (($#)) || { echo "--reference needs a directory" >&2; exit 2; }
            REFERENCE="$(cd "$1" && pwd)" || exit 2
            shift
            ;;
        --keep-cluster) KEEP_CLUSTER=1 ;;
        --skip-clean-run) SKIP_CLEAN=1 ;;
        --tables-only) TARGETS=(results/tables/train.parquet results/tables/eval.parquet) ;;
        --quick)
            SKIP_CLEAN=1
            FROM_REFERENCE=1
            TARGETS=(results/tables/train.parquet results/tables/eval.parquet)
            ;;
        -h | --help)
            awk 'NR > 1 && /^set -euo pipefail/ {exit} NR > 1' "${BASH_SOURCE[0]}"
            exit 0
            ;;
        *)
            echo "unknown argument: $arg (try --help)" >&2
            exit 2
            ;;
    esac
done

log() { printf '[test-slurm %s] %s\n' "$(date -u +%H:%M:%S)" "$*" >&2; }
die() { printf '[test-slurm] FAIL: %s\n' "$*" >&2; exit 1; }

# The venv's snakemake and python, also for the jobs (sbatch --export=ALL).
if [[ -x "$REPO/.venv/bin/snakemake" ]]; then
    export VIRTUAL_ENV="$REPO/.venv"
    export PATH="$VIRTUAL_ENV/bin:$PATH"
fi
command -v snakemake >/dev/null || die "snakemake not found (create .venv: make venv)"
[[ -f "$REPO/$CONFIGFILE" ]] || die "no $CONFIGFILE in $REPO"
[[ -f "$REPO/Snakefile" ]] || die "no Snakefile in $REPO"

WORK="${SWARMSCALE_TEST_DIR:-$(mktemp -d "${TMPDIR:-/tmp}/swarmscale-test-slurm.XXXXXX")}"
mkdir -p "$WORK"
WORK="$(cd "$WORK" && pwd)"

cleanup() {
    local rc=$?
    if [[ -n "$FAULT_PID" ]] && kill -0 "$FAULT_PID" 2>/dev/null; then
        kill -TERM "$FAULT_PID" 2>/dev/null || true
        wait "$FAULT_PID" 2>/dev/null || true
    fi
    if ((KEEP_CLUSTER)); then
        log "cluster left running (--keep-cluster); stop it with $CLUSTER down"
    else
        "$CLUSTER" down || true
    fi
    log "work dir (logs, copies, results): $WORK"
    if ((rc == 0)); then
        log "PASS"
    else
        log "FAILED (exit $rc)"
    fi
}
trap cleanup EXIT

# copy_tree SRC DEST: a workflow tree without outputs, state, venv and git.
copy_tree() {
    mkdir -p "$2"
    tar -C "$1" \
        --exclude=./.git --exclude=./.venv --exclude=./results --exclude=./.snakemake \
        --exclude=__pycache__ --exclude='*.egg-info' --exclude=./.pytest_cache \
        --exclude=./.ruff_cache --exclude=./.gl \
        -cf - . | tar -C "$2" -xf -
}

# copy_workflow DEST: a copy of the snapshot taken at the start, so that every
# run sees the same code even while the checkout changes.
copy_workflow() { copy_tree "$WORK/snapshot" "$1"; }

# run_snakemake DIR LOG ARGS...: snakemake in DIR, output to LOG; returns its rc.
# The package is imported from DIR/src (ahead of the editable install), also
# inside the Slurm jobs (sbatch --export=ALL).
run_snakemake() {
    local dir="$1" out="$2"
    shift 2
    (cd "$dir" && PYTHONPATH="$dir/src${PYTHONPATH:+:$PYTHONPATH}" exec snakemake "$@") \
        >"$out" 2>&1
}

# elapsed_seconds [[D-]H:]M:S: squeue's %M as seconds.
elapsed_seconds() {
    local t="$1" days=0 total=0 part
    if [[ "$t" == *-* ]]; then
        days="${t%%-*}"
        t="${t#*-}"
    fi
    IFS=: read -ra parts <<<"$t"
    for part in "${parts[@]}"; do
        total=$((total * 60 + 10#$part))
    done
    echo $((days * 86400 + total))
}

show_tail() { echo "--- tail of $1" >&2; tail -n 40 "$1" >&2; }

run_id() { sed -n 's/^SLURM run ID: \([0-9a-f-]*\).*/\1/p' "$1" | tail -n 1; }

# check_went_through_slurm LOG: every job Snakemake submitted in the run of LOG
# ran under slurmd and is recorded COMPLETED in the job completion log.
check_went_through_slurm() {
    local out="$1" uuid submitted completed
    uuid="$(run_id "$out")"
    [[ -n "$uuid" ]] || die "no 'SLURM run ID' in $out: the slurm executor did not run"
    submitted="$(grep -c 'has been submitted with SLURM jobid' "$out" || true)"
    completed="$(grep -c "Name=$uuid JobState=COMPLETED" "$JOBCOMP" || true)"
    ((submitted > 0)) || die "no job was submitted through sbatch in $out"
    ((completed == submitted)) \
        || die "$submitted sbatch submissions but $completed COMPLETED records for run $uuid in $JOBCOMP"
    log "run $uuid: $submitted jobs submitted with sbatch, $completed COMPLETED in $JOBCOMP"
}

compare_tables() {
    local a="$1" b="$2" what="$3"
    if ! python -m swarmscale.compare "$a" "$b" train eval >"$WORK/compare-$what.txt" 2>&1; then
        cat "$WORK/compare-$what.txt" >&2
        die "tables differ: local vs $what"
    fi
    log "local vs $what: $(tail -n 1 "$WORK/compare-$what.txt")"
}

T0=$SECONDS
copy_tree "$REPO" "$WORK/snapshot"

# 1. Cluster -------------------------------------------------------------------
log "bringing the cluster up"
t=$SECONDS
"$CLUSTER" up
T_UP=$((SECONDS - t))
[[ -f "$STATE_DIR/slurm.conf" ]] && export SLURM_CONF="$STATE_DIR/slurm.conf"
touch "$JOBCOMP"

# 2. Local reference -------------------------------------------------------------
T_LOCAL=0
if [[ -n "$REFERENCE" ]]; then
    LOCAL_DIR="$REFERENCE"
    log "local reference: existing run in $LOCAL_DIR"
else
    LOCAL_DIR="$WORK/local"
    log "local reference run in $LOCAL_DIR"
    copy_workflow "$LOCAL_DIR"
    t=$SECONDS
    run_snakemake "$LOCAL_DIR" "$WORK/local.log" \
        "${TARGETS[@]}" --workflow-profile "$LOCAL_PROFILE" --cores 2 --configfile "$CONFIGFILE" \
        || { show_tail "$WORK/local.log"; die "local reference run failed"; }
    T_LOCAL=$((SECONDS - t))
fi
for table in train eval; do
    [[ -f "$LOCAL_DIR/results/tables/$table.parquet" ]] \
        || die "no results/tables/$table.parquet in the local reference $LOCAL_DIR"
done

# Targets first: --configfile takes every word after it.
SLURM_ARGS=("${TARGETS[@]}" --workflow-profile "$SLURM_PROFILE"
    --slurm-init-seconds-before-status-checks "$POLL" --configfile "$CONFIGFILE")

# 3. Clean Slurm run -------------------------------------------------------------
T_SLURM=0
if ((!SKIP_CLEAN)); then
    log "slurm run in $WORK/slurm"
    copy_workflow "$WORK/slurm"
    t=$SECONDS
    run_snakemake "$WORK/slurm" "$WORK/slurm.log" "${SLURM_ARGS[@]}" \
        || { show_tail "$WORK/slurm.log"; die "slurm run failed"; }
    T_SLURM=$((SECONDS - t))
    check_went_through_slurm "$WORK/slurm.log"
    compare_tables "$LOCAL_DIR" "$WORK/slurm" slurm
fi

# 4. Fault run: scancel one running train job (one (task, variant): all its seeds), rerun
log "fault run in $WORK/fault"
copy_workflow "$WORK/fault"
if ((FROM_REFERENCE)) && [[ -n "$REFERENCE" ]]; then
    # the reference's outputs (times kept) and Snakemake's records of them, less one job
    cp -a "$REFERENCE/results" "$WORK/fault/results"
    mkdir -p "$WORK/fault/.snakemake"
    cp -a "$REFERENCE/.snakemake/metadata" "$WORK/fault/.snakemake/metadata"
    # the kill-and-resume test's cut (tests/_smoke.py forget_job), from the snapshot's copy
    forgotten="$(cd "$WORK/fault" && PYTHONPATH="$WORK/fault/src${PYTHONPATH:+:$PYTHONPATH}" \
        python tests/_smoke.py --forget "$WORK/fault" "$CONFIGFILE")" \
        || die "could not forget a job of the reference"
    log "fault run starts from the reference run less $forgotten (its training and evaluation)"
fi
FAULT_ARGS=("${SLURM_ARGS[@]}" --retries 0)
t=$SECONDS
run_snakemake "$WORK/fault" "$WORK/fault-1.log" "${FAULT_ARGS[@]}" &
FAULT_PID=$!
victim=""
comment=""
while ((SECONDS - t < WAIT_TIMEOUT)); do
    # %i job id, %k comment (rule_<name>_wildcards_<...>), %Z working
    # directory, %M time it has run ([[d-]h:]m:s)
    while IFS='|' read -r id com dir ran; do
        if [[ "$dir" == "$WORK/fault" && "$com" == rule_train* ]] \
            && (($(elapsed_seconds "$ran") >= CANCEL_AFTER)); then
            victim="$id"
            comment="$com"
            break
        fi
    done < <(squeue --noheader --states=RUNNING --format='%i|%k|%Z|%M' 2>/dev/null || true)
    [[ -n "$victim" ]] && break
    kill -0 "$FAULT_PID" 2>/dev/null || break
    sleep 0.5
done
if [[ -z "$victim" ]]; then
    show_tail "$WORK/fault-1.log"
    die "no running train job of the fault run seen within ${WAIT_TIMEOUT} s"
fi
log "scancel $victim ($comment), running for >= ${CANCEL_AFTER} s"
scancel "$victim"
rc=0
wait "$FAULT_PID" || rc=$?
FAULT_PID=""
((rc != 0)) || die "the run went on as if nothing happened after scancel $victim (exit 0)"
grep -q "JobId=$victim .*JobState=CANCELLED" "$JOBCOMP" \
    || die "job $victim is not recorded CANCELLED in $JOBCOMP (it ended before the scancel?)"
grep -q "SLURM-job '$victim' failed" "$WORK/fault-1.log" \
    || { show_tail "$WORK/fault-1.log"; die "Snakemake did not report job $victim as failed"; }
log "first fault run ended with exit $rc as expected; rerunning the same command"
run_snakemake "$WORK/fault" "$WORK/fault-2.log" "${FAULT_ARGS[@]}" \
    || { show_tail "$WORK/fault-2.log"; die "rerun after scancel failed"; }
T_FAULT=$((SECONDS - t))
victim_rule=${comment#rule_}
victim_rule=${victim_rule%%_wildcards*}  # train, train_ablation or train_seed
grep -q "rule ${victim_rule}:" "$WORK/fault-2.log" \
    || die "the rerun did not run the cancelled ${victim_rule} job again"
check_went_through_slurm "$WORK/fault-2.log"
if [[ -d "$WORK/fault/.snakemake/incomplete" ]] \
    && [[ -n "$(find "$WORK/fault/.snakemake/incomplete" -type f -print -quit)" ]]; then
    die "incomplete markers left in $WORK/fault/.snakemake/incomplete"
fi
compare_tables "$LOCAL_DIR" "$WORK/fault" fault

log "timings: cluster up ${T_UP} s, local ${T_LOCAL} s, slurm ${T_SLURM} s," \
    "fault+rerun ${T_FAULT} s, total $((SECONDS - T0)) s"

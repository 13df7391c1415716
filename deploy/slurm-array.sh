#!/bin/sh
# One Slurm array task per tree of the paper preset: task I trains tree I. A restarted task
# resumes from its checkpoint. Submit, then join once every task has succeeded:
#
#   jobid=$(sbatch --parsable deploy/slurm-array.sh)
#   sbatch --dependency=afterok:$jobid --wrap "target/release/xtask forest-join \
#       out/tree-0.forest out/tree-1.forest out/tree-2.forest --out out/paper.forest"
#
#SBATCH --job-name=handpose-trees
#SBATCH --array=0-2
#SBATCH --cpus-per-task=8
#SBATCH --mem=16G
#SBATCH --requeue
#SBATCH --output=train-%a.log
set -eu
t=$SLURM_ARRAY_TASK_ID
ckpt=ckpt/tree-$t
resume=
[ -f "$ckpt/checkpoint.bin" ] && resume=--resume
mkdir -p out
target/release/xtask train --data /shared/synth --preset paper --tree "$t" \
    --checkpoint "$ckpt" $resume --out "out/tree-$t.forest"

#!/usr/bin/env bash
# Train the shipped vehicle models from scratch: every phase of models/wagdat.pt, then models/mm-mlp.pt.
#
#   bash models/train_shipped.sh [--dry-run]
#
# Reads the dataset of the README's Quick start (WAGDAT_DATA, default data/sumo: `wagdat data sumo --scenario all
# --minutes 20 --seed 1 --seeds 4 --jobs 2 --out data/sumo`) and writes every run under WAGDAT_RUNS (default runs/),
# both relative to the repository root.
# The end products are $WAGDAT_RUNS/wagdat_shipped.pt and $WAGDAT_RUNS/mm_mlp/best.pt: copy them to models/wagdat.pt
# and models/mm-mlp.pt to serve them. Each config carries its own wall-clock budget and thread count; on the 2-core
# machine the whole recipe is many hours (benchmarks/RESULTS.md, "Training", has each phase's time and figures).
# The budgets decide how many updates fit, so a rerun on another machine ends at another point.
# Interrupted? Rerun it: a finished step (its output exists) is skipped, an interrupted training run continues
# with --resume. --dry-run prints the commands and runs none.
set -euo pipefail

DATA=${WAGDAT_DATA:-data/sumo}
RUNS=${WAGDAT_RUNS:-runs}
CONF=wagdat/configs
DRY=0
case "${1:-}" in
  --dry-run) DRY=1 ;;
  "") ;;
  *) echo "error: unknown option ${1} (usage: bash models/train_shipped.sh [--dry-run])" >&2; exit 2 ;;
esac
cd "$(dirname "$0")/.."
if [ "$DRY" = 0 ] && [ ! -f "$DATA/meta.json" ]; then
  echo "error: no dataset at $DATA: build it first (wagdat data sumo --scenario all --minutes 20 --seed 1 --seeds 4 --jobs 2 --out $DATA), or set WAGDAT_DATA" >&2
  exit 2
fi

run() {  # run a command, or print it with --dry-run
  echo "+ $*"
  if [ "$DRY" = 0 ]; then "$@"; fi
}

# train CONFIG OUT INIT [options]: one training run of CONFIG into OUT from the checkpoint INIT ("-": from scratch),
# skipped once OUT/CONFIG_done exists. A run with a training state in OUT continues with --resume (which takes no
# --init-from): an interrupted run, or the same run under a later phase's CONFIG.
train() {
  local config=$1 out=$2 init=$3
  shift 3
  local marker="$out/${config%.toml}_done"
  if [ -f "$marker" ]; then echo "= $out ($config): done"; return; fi
  local start=()
  if [ -f "$out/train_state.pt" ]; then start=(--resume); elif [ "$init" != - ]; then start=(--init-from "$init"); fi
  run wagdat train --dataset "$DATA" --config "$CONF/$config" --out "$out" "${start[@]}" "$@"
  if [ "$DRY" = 0 ]; then touch "$marker"; fi
}

# once OUT COMMAND...: a checkpoint command that writes the file OUT, skipped once it exists.
once() {
  local out=$1
  shift
  if [ -f "$out" ]; then echo "= $out: done"; return; fi
  run "$@"
}

# decoder_round NAME_A NAME_B START OUT: two two-epoch runs of the samples' decoder from START (configs
# vehicles_NAME.toml, every epoch kept), then the mean of their four epochs' weights as OUT.
decoder_round() {
  local a=$1 b=$2 start=$3 out=$4
  train "vehicles_$a.toml" "$RUNS/wagdat_$a" "$start" --epochs 2
  train "vehicles_$b.toml" "$RUNS/wagdat_$b" "$start" --epochs 2
  once "$out" wagdat checkpoint average "$RUNS/wagdat_$a/epoch_001.pt" "$RUNS/wagdat_$a/epoch_002.pt" \
    "$RUNS/wagdat_$b/epoch_001.pt" "$RUNS/wagdat_$b/epoch_002.pt" --out "$out"
}

# Phases 1-3: one run, resumed with each config (the budget counts every phase: 30, 105, 150 minutes).
for phase in vehicles.toml vehicles_finetune.toml vehicles_finetune2.toml; do
  train "$phase" "$RUNS/wagdat" -
done
train vehicles_finetune3.toml "$RUNS/wagdat_ft3" "$RUNS/wagdat/best.pt"   # phase 4
once "$RUNS/wagdat_ft3/kmeans.pt" wagdat checkpoint sampling "$RUNS/wagdat_ft3/best.pt" --select kmeans \
  --candidates 2 --order progress --out "$RUNS/wagdat_ft3/kmeans.pt"
train vehicles_point.toml "$RUNS/wagdat_point" "$RUNS/wagdat_ft3/kmeans.pt"   # the single sample
once "$RUNS/wagdat_point/sobol.pt" wagdat checkpoint sampling "$RUNS/wagdat_point/best.pt" --noise sobol \
  --candidates 1.6 --out "$RUNS/wagdat_point/sobol.pt"
train vehicles_finetune5.toml "$RUNS/wagdat_ft5" "$RUNS/wagdat_point/sobol.pt"   # phase 5

for r in kl variety; do   # phase 6: a soup of phase 5 and two fine-tunes of it
  train "vehicles_ft6_$r.toml" "$RUNS/wagdat_ft6_$r" "$RUNS/wagdat_ft5/best.pt"
done
once "$RUNS/wagdat_soup.pt" wagdat checkpoint average "$RUNS/wagdat_ft5/best.pt" "$RUNS/wagdat_ft6_kl/best.pt" \
  "$RUNS/wagdat_ft6_variety/best.pt" --out "$RUNS/wagdat_soup.pt"

for r in freebits highway; do   # phase 7: each fine-tune at its best and after its first epoch
  train "vehicles_ft7_$r.toml" "$RUNS/wagdat_ft7_$r" "$RUNS/wagdat_soup.pt"
  train "vehicles_ft7_$r.toml" "$RUNS/wagdat_ft7_${r}_e1" "$RUNS/wagdat_soup.pt" --epochs 1
done
once "$RUNS/wagdat_soup7.pt" wagdat checkpoint average "$RUNS/wagdat_soup.pt" \
  "$RUNS/wagdat_ft7_freebits_e1/best.pt" "$RUNS/wagdat_ft7_freebits/best.pt" \
  "$RUNS/wagdat_ft7_highway_e1/best.pt" "$RUNS/wagdat_ft7_highway/best.pt" --out "$RUNS/wagdat_soup7.pt"

for r in euclidean euclidean_hr; do   # phase 9: the variety term on the distance
  train "vehicles_ft9_$r.toml" "$RUNS/wagdat_ft9_$r" "$RUNS/wagdat_soup7.pt" --epochs 1
done
once "$RUNS/wagdat_soup9.pt" wagdat checkpoint average "$RUNS/wagdat_soup7.pt" "$RUNS/wagdat_ft9_euclidean/best.pt" \
  "$RUNS/wagdat_ft9_euclidean_hr/best.pt" --out "$RUNS/wagdat_soup9.pt"

for r in ft10_ui ft11_ui ft11_hr ft12_sq ft12_hr_sq; do   # phase 10: two rounds of one-epoch soups
  train "vehicles_$r.toml" "$RUNS/wagdat_$r" "$RUNS/wagdat_soup9.pt" --epochs 1
done
once "$RUNS/wagdat_soup10a.pt" wagdat checkpoint average "$RUNS/wagdat_soup9.pt" "$RUNS/wagdat_ft10_ui/best.pt" \
  "$RUNS/wagdat_ft11_ui/best.pt" "$RUNS/wagdat_ft11_hr/best.pt" "$RUNS/wagdat_ft12_sq/best.pt" \
  "$RUNS/wagdat_ft12_hr_sq/best.pt" --out "$RUNS/wagdat_soup10a.pt"
for r in ft13_ui ft13_sq; do
  train "vehicles_$r.toml" "$RUNS/wagdat_$r" "$RUNS/wagdat_soup10a.pt" --epochs 1
done
once "$RUNS/wagdat_soup10.pt" wagdat checkpoint average "$RUNS/wagdat_soup10a.pt" "$RUNS/wagdat_ft13_ui/best.pt" \
  "$RUNS/wagdat_ft13_sq/best.pt" --out "$RUNS/wagdat_soup10.pt"
once "$RUNS/wagdat_quantile.pt" wagdat checkpoint sampling "$RUNS/wagdat_soup10.pt" --noise quantile --select iid \
  --out "$RUNS/wagdat_quantile.pt"   # quantile noise (session 20)

# The single sample's own decoder (session 23), trained longer (sessions 24-25).
train vehicles_point_decoder.toml "$RUNS/wagdat_point_decoder" "$RUNS/wagdat_quantile.pt"
train vehicles_point_decoder_ui.toml "$RUNS/wagdat_point_decoder_ui" "$RUNS/wagdat_point_decoder/best.pt"
train vehicles_point_cosine.toml "$RUNS/wagdat_point_cosine" "$RUNS/wagdat_point_decoder_ui/best.pt"
train vehicles_point_cosine2.toml "$RUNS/wagdat_point_cosine2" "$RUNS/wagdat_point_cosine/best.pt"
train vehicles_point_cosine3.toml "$RUNS/wagdat_point_cosine3" "$RUNS/wagdat_point_cosine2/best.pt"

# Early controls from the latent (session 33), trained on the whole horizon at a rate of 1e-4 for two epochs; the
# sampling step only records the settings the run already has (iid draws of the quantile noise).
train vehicles_ft33_early_control_slow.toml "$RUNS/wagdat_ft33_early_control_slow" \
  "$RUNS/wagdat_point_cosine3/best.pt" --epochs 2
once "$RUNS/wagdat_early_control.pt" wagdat checkpoint sampling "$RUNS/wagdat_ft33_early_control_slow/best.pt" \
  --noise quantile --select iid --out "$RUNS/wagdat_early_control.pt"
# The whole samples' decoder at the same rate (session 34), three epochs; the shipped file is the mean of the second
# and third epochs' weights (the config keeps every epoch's).
train vehicles_ft34_decoder_slow.toml "$RUNS/wagdat_ft34_decoder_slow" "$RUNS/wagdat_early_control.pt" --epochs 3
once "$RUNS/wagdat_decoder34.pt" wagdat checkpoint average "$RUNS/wagdat_ft34_decoder_slow/epoch_002.pt" \
  "$RUNS/wagdat_ft34_decoder_slow/epoch_003.pt" --out "$RUNS/wagdat_decoder34.pt"
# The same decoder again from that file (session 35), two runs of two epochs side by side (one thread each): half
# the rate, and the roundabout's scenes twice per epoch (as the intersection's); the mean of their four epochs'
# weights is the second round's start.
decoder_round ft35_decoder_slower ft35_decoder_ra "$RUNS/wagdat_decoder34.pt" "$RUNS/wagdat_decoder35.pt"
# A second round from that mean, both at half the rate: the roundabout twice per epoch, and the highway ramp twice;
# the mean of these four epochs' weights (shipped in session 35).
decoder_round ft35_round2_ra ft35_round2_hr "$RUNS/wagdat_decoder35.pt" "$RUNS/wagdat_round2.pt"
# A third round from that mean (session 36): the roundabout twice in both runs, one of them with three times the
# context dropout; then a fourth to an eighth (sessions 37-39): the roundabout twice, and the highway ramp twice,
# with new seeds. Each round's start is the mean of the round before's four epochs.
decoder_round ft36_round3_ra ft36_round3_dropout "$RUNS/wagdat_round2.pt" "$RUNS/wagdat_round3.pt"
decoder_round ft37_round4_ra ft37_round4_hr "$RUNS/wagdat_round3.pt" "$RUNS/wagdat_round4.pt"
decoder_round ft37_round5_ra ft37_round5_hr "$RUNS/wagdat_round4.pt" "$RUNS/wagdat_round5.pt"
decoder_round ft38_round6_ra ft38_round6_hr "$RUNS/wagdat_round5.pt" "$RUNS/wagdat_round6.pt"
decoder_round ft38_round7_ra ft38_round7_hr "$RUNS/wagdat_round6.pt" "$RUNS/wagdat_round7.pt"
decoder_round ft39_round8_ra ft39_round8_hr "$RUNS/wagdat_round7.pt" "$RUNS/wagdat_round8.pt"
# A ninth round with the faster first correction (session 40): the first step's steering-rate bound tripled in
# every decoder. The single sample's decoder, which the rounds do not train, then adapts to it alone for three
# epochs on its own term (1.5 minutes an epoch with --threads 2).
decoder_round ft40_first3_ra ft40_first3_hr "$RUNS/wagdat_round8.pt" "$RUNS/wagdat_first3.pt"
train vehicles_ft40_first3_point.toml "$RUNS/wagdat_ft40_first3_point" "$RUNS/wagdat_first3.pt" --epochs 3
# A tenth round (session 41), the ninth's two runs again with new seeds from the point phase's best.pt: the ninth
# round's mean with its adapted single sample's decoder, which the rounds do not train (nor the parts it reads), so
# the model's single sample is the point phase's.
decoder_round ft40_first3_round2_ra ft40_first3_round2_hr "$RUNS/wagdat_ft40_first3_point/best.pt" \
  "$RUNS/wagdat_round10.pt"
# An eleventh (session 41) and a twelfth (session 45), the same two runs with new seeds from the round before's mean.
decoder_round ft41_round11_ra ft41_round11_hr "$RUNS/wagdat_round10.pt" "$RUNS/wagdat_round11.pt"
decoder_round ft45_round12_ra ft45_round12_hr "$RUNS/wagdat_round11.pt" "$RUNS/wagdat_round12.pt"
# A thirteenth (session 45) with the graph's edges out to 45 m (graph.edge_threshold_m, 30 m until then; every config
# from here on), then the single sample's decoder adapted to them alone for three epochs, as in session 40.
decoder_round ft45_edges45_ra ft45_edges45_hr "$RUNS/wagdat_round12.pt" "$RUNS/wagdat_edges45.pt"
train vehicles_ft45_edges45_point.toml "$RUNS/wagdat_ft45_edges45_point" "$RUNS/wagdat_edges45.pt" --epochs 3
# A fourteenth (session 46; run in session 45), the thirteenth's two runs again with new seeds from the point phase's
# best.pt, as the tenth round was run from the ninth's.
decoder_round ft45_edges45_round2_ra ft45_edges45_round2_hr "$RUNS/wagdat_ft45_edges45_point/best.pt" \
  "$RUNS/wagdat_round14.pt"
# A fifteenth (session 47; run in session 46) and a sixteenth (session 47), the same two runs with new seeds from the
# round before's mean.
decoder_round ft46_edges45_round3_ra ft46_edges45_round3_hr "$RUNS/wagdat_round14.pt" "$RUNS/wagdat_round15.pt"
decoder_round ft47_edges45_round4_ra ft47_edges45_round4_hr "$RUNS/wagdat_round15.pt" "$RUNS/wagdat_round16.pt"
# A decoder of their own for the scenes without a context map (session 36; from the last round, since session 40
# with the faster first correction, since session 45 as vehicles_ft45_edges45_nomap.toml), a copy of the samples'
# decoder trained alone for one epoch on the scenes context dropout hides (0.99 of them); the scenes with a map decode
# as before. Sessions 36-47 ran it with --threads 2 (7-9 minutes); the config's one thread takes about twice as long.
train vehicles_ft45_edges45_nomap.toml "$RUNS/wagdat_ft45_edges45_nomap" "$RUNS/wagdat_round16.pt" --epochs 1
once "$RUNS/wagdat_shipped.pt" cp "$RUNS/wagdat_ft45_edges45_nomap/best.pt" "$RUNS/wagdat_shipped.pt"

train mm_mlp.toml "$RUNS/mm_mlp" -   # the MM-MLP baseline

echo "done: $RUNS/wagdat_shipped.pt and $RUNS/mm_mlp/best.pt (copy them to models/wagdat.pt and models/mm-mlp.pt)"

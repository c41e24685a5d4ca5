# Training images/s of the main job's step at each input shape, taking turns (experiments/results/input-shape/):
# fp32 with the instruction sets capped to AVX2 (the AVX2 stand-in), then bf16 natively; run from the repository root
B=build/ragrasp
for round in 1 2; do
for n in 192 224x192 256x192 224; do
  ATEN_CPU_CAPABILITY=avx2 ONEDNN_MAX_CPU_ISA=AVX2 OPENBLAS_CORETYPE=Haswell $B bench experiments/results/input-shape/bench-fp32-$n.yaml --paths eager --batches 1 --train-batch 8 --train-steps 8 --data-images 0 --threads 2 2>&1 | grep -i "train" | sed "s/^/fp32-standin $n round $round: /"
done
for n in 192 224x192 256x192 224; do
  $B bench experiments/results/input-shape/bench-bf16-$n.yaml --paths eager --batches 1 --train-batch 8 --train-steps 8 --data-images 0 --threads 2 2>&1 | grep -i "train" | sed "s/^/bf16 $n round $round: /"
done
done
echo BENCH DONE

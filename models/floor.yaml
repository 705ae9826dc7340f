name: arlayout-floor-synth
model: floor.onnx
task: floor probability (binary)
input:
  size_wh:
  - 256
  - 192
  color_order: RGB
  layout: NCHW
  scale: 0.00392156862745098
  mean:
  - 0.485
  - 0.456
  - 0.406
  std:
  - 0.229
  - 0.224
  - 0.225
  name: image
output:
  kind: probability
  floor_classes:
  - 0
  name: floor_prob
provenance: trained by arlayout (python -m models.training.train_floor) from scratch
  on its own synthetic renders (pipeline.synthroom, domain randomised); no external
  data or weights
licence: same as arlayout
training:
  command: python -m models.training.train_floor --n-train 2400 --n-heldout 100 --minutes
    32 --batch 8 --p-half 0.75 --out models/floor.onnx --cache /tmp/arlayout_floor
  stopped: stopped by hand at step 1225 (1760 s of training, during the cosine decay,
    lr about 0.06 x max) to meet a deadline; exported from the step-1225 checkpoint
    with --export-checkpoint
  steps: 1225
  batch: 8
  epochs: 4.08
  lr_max: 0.004
  optimizer: AdamW (weight decay 1e-4), warm-up 20 steps then time-based cosine
  loss: BCE + 0.5 soft Dice
  final_loss_approx: 0.43
  p_half_resolution: 0.75
  seed: 0
  threads: 2
  seconds: 1760
  machine: 2 shared CPU cores (load 7-12 from other jobs), torch 2.13 CPU
  data:
    train_renders: 2400
    heldout_renders: 100
    train_seeds: 1000000..1002399
    heldout_seeds: 9000000..9000099
    render_size_wh:
    - 256
    - 192
    floor_fraction: 0.567
    data_seconds: 660
    generator: models.training.data (pipeline.synthroom + randomize_room_spec), 2
      processes in parallel
  parameters: 165521
  onnx_bytes: 667273
  onnx_max_abs_diff_vs_torch: 6.6e-07
  opset: 17
metrics:
  synthetic_heldout_iou_mean_model_only: 0.787
  synthetic_heldout_iou_median_model_only: 0.8627
  synthetic_heldout_n: 100
  bench_segment:
    command: python bench/segment.py --n 100 --size 640x480
    measured_utc: '2026-12-13T21:10:34Z'
    synthetic_render_size_wh:
    - 640
    - 480
    synthetic priors | onnx:
      iou_mean: 0.8003
      n: 100
      ms_per_image: 11.8
    synthetic no priors | onnx:
      iou_mean: 0.7963
      n: 100
      ms_per_image: 9.8
    synthetic priors | grabcut:
      iou_mean: 0.7929
      n: 100
      ms_per_image: 338.7
    synthetic no priors | grabcut:
      iou_mean: 0.6968
      n: 100
      ms_per_image: 985.1
    synthetic priors | auto:
      iou_mean: 0.8525
      n: 100
      ms_per_image: 366.2
    synthetic no priors | auto:
      iou_mean: 0.8248
      n: 100
      ms_per_image: 485.5
    hypersim (no board) | onnx:
      iou_mean: 0.1302
      n: 1
      ms_per_image: 41.7
    hypersim (no board) | grabcut:
      iou_mean: 0.1869
      n: 1
      ms_per_image: 2643.6
    hypersim (no board) | auto:
      iou_mean: 0.1145
      n: 1
      ms_per_image: 3980.1
    no-floor | onnx:
      floor_fraction_max: 0.6384
      n: 4
    no-floor | grabcut:
      floor_fraction_max: 0.5129
      n: 4
    no-floor | auto:
      floor_fraction_max: 0.7118
      n: 4
    stage-12MP (auto, priors) | auto:
      iou_mean: 0.9947
      n: 1
      ms_per_image: 724.0
limitations: 'Trained on 2400 synthetic renders only, for 1225 CPU steps (cut short
  by a shared 2-core machine): far below the issue''s targets. bench/segment.py: held-out
  synthetic IoU (100 renders, 640x480) onnx 0.80, auto 0.85 with priors (median 0.96),
  GrabCut alone 0.79. Real photos: the Hypersim bathroom IoU 0.13 (walls taken for
  floor); outdoor ADE20K frames and the NYUv2 frame get 50-75 % ''floor'' (target
  < 2 %); on the book''s IMG_0217 it misses the glossy floor beyond the plastic sheet
  (IMG_0214 is right). Use auto (which checks the model against the board''s priors
  and falls back to GrabCut) and prefer a board; a better model can be dropped in
  with --segmenter-model.'
created_utc: '2026-12-13T20:58:21Z'

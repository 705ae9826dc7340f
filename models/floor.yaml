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
  on its own synthetic renders (pipeline.synthroom, domain randomised) and, in the
  second stage, pictures with no floor (wall crops of those renders and scikit-image's
  bundled photographs); no external data or weights
licence: same as arlayout
training:
  stages:
  - command: python -m models.training.train_floor --n-train 2400 --n-heldout 100
      --minutes 32 --batch 8 --p-half 0.75 --out models/floor.onnx --cache /tmp/arlayout_floor
    stopped: stopped by hand at step 1225 (1760 s of training, during the cosine decay,
      lr about 0.06 x max) to meet a deadline; exported from the step-1225 checkpoint
      with --export-checkpoint
    steps: 1225
    batch: 8
    lr_max: 0.004
    seconds: 1760
    threads: 2
    seed: 0
    p_half_resolution: 0.75
    final_loss_approx: 0.43
    machine: 2 shared CPU cores (load 7-12 from other jobs), torch 2.13 CPU
  - command: python -m models.training.train_floor --n-train 2400 --n-heldout 100
      --minutes 75 --batch 8 --p-half 0.75 --lr 0.002 --seed 1 --threads 1 --init
      FIRST_STAGE.pt --p-negative 0.15 --out models/floor.onnx --cache /tmp/arlayout_floor
    init: the first stage's weights at its step 1225 (FIRST_STAGE.pt)
    steps: 19700
    batch: 8
    lr_max: 0.002
    seconds: 4500.1
    threads: 1
    seed: 1
    p_half_resolution: 0.75
    final_loss: 0.1717
    p_negative: 0.15
    negatives:
      n: 221
      photos:
      - astronaut
      - camera
      - chelsea
      - coffee
      - rocket
      - horse
      - hubble_deep_field
      - clock
      - coins
      - immunohistochemistry
      - moon
      - page
      - text
      - colorwheel
      kinds: wall crops of the training renders + scikit-image photographs
    machine: 2 shared CPU cores (load 1-8 from other jobs; nice 19), torch 2.13 CPU
  steps: 20925
  batch: 8
  optimizer: AdamW (weight decay 1e-4), warm-up 20 steps then time-based cosine
  loss: BCE + 0.5 soft Dice
  seconds: 6260.1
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
  onnx_max_abs_diff_vs_torch: 2.0563602447509766e-06
  opset: 17
metrics:
  synthetic_heldout_iou_mean_model_only: 0.894
  synthetic_heldout_iou_median_model_only: 0.9635
  synthetic_heldout_n: 100
  first_stage_synthetic_heldout_iou_mean_model_only: 0.787
  bench_segment:
    command: python bench/segment.py --n 100 --size 640x480
    measured_utc: '2026-12-14T01:11:57Z'
    synthetic_render_size_wh:
    - 640
    - 480
    synthetic priors | onnx:
      iou_mean: 0.8992
      n: 100
      ms_per_image: 9.2
    synthetic no priors | onnx:
      iou_mean: 0.903
      n: 100
      ms_per_image: 8.6
    synthetic priors | grabcut:
      iou_mean: 0.7929
      n: 100
      ms_per_image: 250.8
    synthetic no priors | grabcut:
      iou_mean: 0.6968
      n: 100
      ms_per_image: 864.1
    synthetic priors | auto:
      iou_mean: 0.9067
      n: 100
      ms_per_image: 202.8
    synthetic no priors | auto:
      iou_mean: 0.8593
      n: 100
      ms_per_image: 355.3
    hypersim (no board) | onnx:
      iou_mean: 0.1417
      n: 1
      ms_per_image: 23.0
    hypersim (no board) | grabcut:
      iou_mean: 0.1869
      n: 1
      ms_per_image: 1677.0
    hypersim (no board) | auto:
      iou_mean: 0.1437
      n: 1
      ms_per_image: 1367.1
    no-floor | onnx:
      floor_fraction_max: 0.5326
      n: 4
    no-floor | grabcut:
      floor_fraction_max: 0.5129
      n: 4
    no-floor | auto:
      floor_fraction_max: 0.6052
      n: 4
    stage-12MP (auto, priors) | auto:
      iou_mean: 0.9947
      n: 1
      ms_per_image: 460.0
limitations: 'Trained on 2400 synthetic renders (plus 221 pictures with no floor)
  for 20925 CPU steps in two stages on a shared 2-core machine: below the issue''s
  targets. bench/segment.py: held-out synthetic IoU (100 renders, 640x480) onnx 0.90,
  auto 0.91 with priors (median 0.98), GrabCut alone 0.79. Real photos: the Hypersim
  bathroom IoU 0.14 (walls taken for floor); the outdoor ADE20K frames and the NYUv2
  frame get 19-53 % ''floor'' (target < 2 %). On the book''s IMG_0217 auto now covers
  the glossy floor (the first stage kept only the plastic sheet); on IMG_0214 it leaves
  out the plastic sheet''s dark left side (81 % of the floor below the far wall, against
  99 % for the first stage). Use auto (which checks the model against the board''s
  priors and falls back to GrabCut) and prefer a board; a better model can be dropped
  in with --segmenter-model.'
created_utc: '2026-12-13T23:18:59Z'

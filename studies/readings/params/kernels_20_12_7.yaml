# Reading `kernels_20_12_7` (plan.yaml): the kernel sentence read as kernel sizes, 20, 12 and
# 7 pixels with strides 4, 2, 1 and TensorFlow's "same" padding (cdr.agents.networks.
# LargeKernelCNN). The CNN only.
extends: ../params.yaml

agent:
  cnn_architecture: kernels_20_12_7

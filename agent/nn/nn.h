// agent/nn: the neural core on Eigen alone — layers with backward passes, AdamW, LoRA and the
// safetensors model files — that the slow and fast systems are built from. Including this
// header gives the whole core; each part can also be included on its own.
//
// Conventions (README, "Neural core"): activations are column-major [features x tokens] (tensor.h);
// a batch is per-sample blocks of columns (Layout); parameters are row-major PyTorch-shaped
// tensors with PyTorch-style names (param.h); every layer is a template instantiated for float
// (training, inference) and double (gradient checks).
#pragma once

#include "agent/nn/attention.h"
#include "agent/nn/blocks.h"
#include "agent/nn/dit_infer.h"
#include "agent/nn/embedding.h"
#include "agent/nn/layers.h"
#include "agent/nn/lora.h"
#include "agent/nn/loss.h"
#include "agent/nn/optim.h"
#include "agent/nn/param.h"
#include "agent/nn/recurrent.h"
#include "agent/nn/safetensors.h"
#include "agent/nn/sequence.h"
#include "agent/nn/tensor.h"

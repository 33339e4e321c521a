// agent/nn: the neural core on Eigen alone — layers with backward passes, AdamW, LoRA and the
// safetensors model files — that the slow and fast systems are built from.
// (Headers arrive with the neural-core issues.)
#pragma once

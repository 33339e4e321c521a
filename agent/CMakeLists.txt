# agent/nn, agent/slow, agent/fast, agent/model, agent/baselines, agent/runtime, agent/train and agent/eval are
# one target each (DESIGN.md); nn depends on core and Eigen only.
add_subdirectory(nn)
add_subdirectory(slow)
add_subdirectory(fast)
add_subdirectory(model)
add_subdirectory(baselines)
add_subdirectory(runtime)
add_subdirectory(train)
add_subdirectory(eval)

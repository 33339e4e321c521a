# Training (namespace fsd::agent::train): samples and frames of a data set, the normalisation
# fitted to its train split, TW-MSE, the two-stage trainer with its checkpoints, and the loss
# curves (Figure 5).
fsd_add_module(NAME train DIR ${CMAKE_CURRENT_SOURCE_DIR}
  PUBLIC_DEPS agent
  PRIVATE_DEPS nlohmann_json::nlohmann_json opencv_imgcodecs opencv_imgproc)

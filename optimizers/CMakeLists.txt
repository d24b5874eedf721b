# The optimizer layer: the Optimizer interface, Gauss-Newton, the frozen-
# weights and model-selection drivers, and the registry. The NLopt and Ceres
# backends are shared objects of their own, loaded when a configuration
# chooses them (backend_module.h), so that the program does not load their
# libraries otherwise.
add_library(pemcal_optimizers
  optimizer.cc
  frozen_weights.cc
  model_selection.cc
  gauss_newton.cc
  register_optimizers.cc
  backend_module.cc
)
add_library(pemcal::optimizers ALIAS pemcal_optimizers)
pemcal_target_defaults(pemcal_optimizers)
target_link_libraries(pemcal_optimizers PUBLIC pemcal_framework PRIVATE ${CMAKE_DL_LIBS})
target_compile_definitions(pemcal_optimizers PRIVATE PEMCAL_BACKEND_BUILD_DIR="${PROJECT_BINARY_DIR}")

# libpemcal_nlopt.so and libpemcal_ceres.so, next to build/pemcal.
add_library(pemcal_nlopt SHARED nlopt_optimizer.cc nlopt_backend.cc)
target_link_libraries(pemcal_nlopt PUBLIC pemcal_optimizers PRIVATE NLopt::nlopt)
add_library(pemcal_ceres SHARED ceres_optimizer.cc ceres_backend.cc)
target_link_libraries(pemcal_ceres PUBLIC pemcal_optimizers PRIVATE Ceres::ceres)
foreach(backend pemcal_nlopt pemcal_ceres)
  pemcal_target_defaults(${backend})
  set_target_properties(${backend} PROPERTIES LIBRARY_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR})
endforeach()

add_library(stance_solver
  residual.cpp
  solver.cpp
  levenberg_marquardt.cpp
  bfgs.cpp)
target_link_libraries(stance_solver PUBLIC stance_kinematics)

# The pendulum-lli executable. Links the rig backend when lli/hw built it (libgpiod found).
add_executable(pendulum-lli main.cpp bench.cpp)
target_link_libraries(pendulum-lli PRIVATE pendulum::lli_core CLI11::CLI11 fmt::fmt Threads::Threads)
if(TARGET pendulum_lli_rig)
  target_link_libraries(pendulum-lli PRIVATE pendulum_lli_rig)
  target_compile_definitions(pendulum-lli PRIVATE PENDULUM_HAVE_RIG)
endif()
install(TARGETS pendulum-lli RUNTIME DESTINATION bin)

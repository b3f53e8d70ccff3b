# The environments agents train in: the in-process twin, or pendulum-lli over ZeroMQ (the C++
# client of the pendulum.v1 protocol). May depend on sim/, proto/ and base/, never on lli/.
add_library(pendulum_env src/make_environment.cpp src/randomization.cpp src/lli_client.cpp)
add_library(pendulum::env ALIAS pendulum_env)
target_include_directories(pendulum_env PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
# pendulum::proto is public: the client answers with the protocol's own messages.
target_link_libraries(pendulum_env PUBLIC pendulum::sim pendulum::base pendulum::proto PRIVATE cppzmq fmt::fmt)

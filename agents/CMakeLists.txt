# agents/: RL agents and their infrastructure. May depend on sim/, proto/ and base/, never on lli/.
add_subdirectory(env)
add_subdirectory(experiment)
add_subdirectory(nn)
add_subdirectory(qlearn)
add_subdirectory(dqn)
add_subdirectory(baseline)

#include "pendulum/qlearn/cli.hpp"

int main(int argc, char** argv) { return pendulum::qlearn::main_cli(argc, argv); }

#pragma once
// pendulum-qlearn's command line (train / eval / bench). A library function so that tests can run
// the real program in-process.
namespace pendulum::qlearn {
int main_cli(int argc, char** argv);
}

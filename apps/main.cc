// quadsmc: design the flight controller of a quadrotor. Sub-commands live in
// apps/*_command.cc; apps/command.cc parses and maps errors onto exit codes.
#include <iostream>

#include "apps/command.h"

int main(int argc, char** argv) { return quadsmc::apps::Main(argc, argv, std::cout, std::cerr); }

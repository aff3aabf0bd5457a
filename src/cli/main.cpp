#include "cli/commands.h"

int main(int argc, char **argv) {
    return cylcast::run_cli(argc, argv);
}

// `thixodem dem` arrives with the DEM engine (issue 3); until then it is not registered.
#include "app/commands.hpp"
namespace thixodem::app {
void add_dem_command(CLI::App&, int&) {}
}

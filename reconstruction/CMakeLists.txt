# reconstruction: scan store bookkeeping, pairing, hexahedra, slicing geometry. GL-free.
# Depends on io only. Its sources arrive with the renderer issue (#3); until then the
# target carries the dependency edge so that higher layers link against the right thing.
add_library(echoslice_reconstruction INTERFACE)
add_library(echoslice::reconstruction ALIAS echoslice_reconstruction)
target_link_libraries(echoslice_reconstruction INTERFACE echoslice::io)

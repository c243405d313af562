# dmu::protocol: what crosses the bus, in the project's own types, and the bus ports (README.md).
dmu_library(protocol SOURCES src/messages.cpp src/inprocess_bus.cpp PUBLIC dmu::model)

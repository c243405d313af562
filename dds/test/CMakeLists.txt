# The DDS adapter's conversions (no participant is created: the IDL types only).
dmu_unit_tests(convert SOURCES test_convert.cpp LINK dmu::dds)

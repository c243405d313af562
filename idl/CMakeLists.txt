dmu_idl_library(dmu_msg dmu::msg IDL dmu.idl)

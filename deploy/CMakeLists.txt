# deploy/: Fast DDS XML profiles (profiles/), the discovery server and multi-machine launch scripts (launch/).
# Nothing to build; tests/idl/test_profiles.cpp loads every profile.

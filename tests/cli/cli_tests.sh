case_dummy() { :; }

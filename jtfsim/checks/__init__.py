"""Checking scenarios against their `expect` sections: which files (`targets`), what they
showed (`measure`), whether each expectation holds (`evaluate`), running them together
(`runner`) and the JUnit report (`junit`). `jtfsim check` and the pytest plugin use these."""

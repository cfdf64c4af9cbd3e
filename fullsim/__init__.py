"""fullsim package."""

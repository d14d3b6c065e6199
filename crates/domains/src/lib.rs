//! help-domains: the worlds HELP agents learn in.

//! help-rl: the learners.

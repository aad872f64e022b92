"""The paper's decomposition of the inverse kinematics into 3-input component learners."""

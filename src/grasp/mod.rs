//! Grasp forces: grasp matrix, grasping force optimisation (paper eq. 7), force balancing (eq. 6) and the
//! virtual spring framework (eq. 9).

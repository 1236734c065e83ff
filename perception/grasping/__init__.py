"""Task-oriented grasp planning (thesis 4.6.3–4.6.4): task models on keypoint frames, grasp
scores (Eq. 4–8), candidate synthesis with URDF hands and eigengrasps (Algorithm 1), and
lift tests in pybullet."""

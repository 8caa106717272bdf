"""The robot: its model as data (`model`: the dataclasses; `catalog`: MobileSim's robots;
`stagefile`: a user's own, in MobileSim's syntax; `models`: all of them by name), ARIA's
semantics of its commands and its odometry (`aria`), Stage's position model that moves it
(`motion`) and its MuJoCo model with the contact slots (`mjcf`)."""

"""The robot: its parameters (`peoplebot`), ARIA's semantics of its commands and its
odometry (`aria`), Stage's position model that moves it (`motion`) and its MuJoCo model
with the contact slots (`mjcf`)."""

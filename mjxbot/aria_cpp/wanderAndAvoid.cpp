// The seed report's Appendix A (Source File), transcribed verbatim from
// robot-controller-report.txt with the PDF line numbers stripped; the only
// change: comments the PDF wrapped onto a second (or third) line are re-joined onto one line.
#include <iostream>
#include <stdlib.h>
#include <math.h>
#include <Aria.h>

#include "wanderAndAvoid.h"

// PID variables
double dState; // Last position input
double iState; // Integrator state
double iMax, iMin;

// Maximum and minimum allowable integrator state
double iGain, // integral gain
          pGain, // proportional gain
          dGain; // derivative gain

// Calculates a random integer between min and max inclusive
int randomBetween(int min, int max) {
    return rand() % (max - min + 1) + min;
}

// Pythagoras theorem for distance calculation for random turning
double distanceBetween(double x1, double y1, double x2, double y2) {
    return sqrt((x2 - x1) * (x2 - x1) + (y2-y1) * (y2-y1));
}

// Updates the PID values
double updatePID(double error, double position)
{
    double pTerm,
          dTerm, iTerm;
    pTerm = pGain * error;
    // calculate the proportional term

    // calculate the integral state with appropriate limiting
    iState += error;
    if (iState > iMax) {
        iState = iMax;
    } else if (iState < iMin) {
        iState = iMin;
    }

    iTerm = iGain * iState; // calculate the integral term
    dTerm = dGain * (position - dState);
    dState = position;

    return pTerm + iTerm - dTerm;
}

// Constructor
FSM::FSM() : ArAction("FSM")
{
    currentState = WANDER;

    // Zero the starting wander coordinates
    startWanderX = 0;
    startWanderY = 0;
    wanderDistance = randomBetween(500, 1500);

    speed = FULL_SPEED; // 0.5m/s
    deltaHeading = 0; // 0 degrees

    // Set PID values
    pGain = 0.02;
    iGain = 0;
    dGain = 2;
}

boolean obstacleLeft = false;

// Body of action
ArActionDesired * FSM::fire(ArActionDesired d)
{
    // Read sonar readings
    leftSonar = myRobot->getClosestSonarRange(-20, 100);
    rightSonar = myRobot->getClosestSonarRange(-100, 20);
    frontSonar = myRobot->getClosestSonarRange(-20, 20);

    // The current distance we have travelled this cycle from when we
    // started wandering
    double currentDistance = distanceBetween(startWanderX, startWanderY,
    myRobot->getX(), myRobot->getY());

    switch (currentState) {
    case WANDER:
        printf("Wandering \n");
        speed = FULL_SPEED;

        // Set us back to moving straight
        deltaHeading = 0;

        if (frontSonar < (OBSTACLE_DISTANCE + 1000)) { // +1000 ensures we have enough time to slow down before hitting the obstacle
            currentState = OBSTACLE_INFRONT;
            obstacleLeft = (leftSonar < rightSonar);
        } else if (leftSonar < FIND_WALL_DISTANCE) {
            currentState = FOLLOW_WALL_LEFT;
        } else if (rightSonar < FIND_WALL_DISTANCE) {
            currentState = FOLLOW_WALL_RIGHT;
        }

        if (currentState == WANDER) { // If no change was made to the state then we can check if we've wandered too far
            if (currentDistance > wanderDistance) { // Random distance between 0.5m and 1.5m
                currentState = TURN_RANDOMLY;
                startedRandom.setToNow();
            }
        }
        break;

    case OBSTACLE_INFRONT:
        printf("Obstacle infront \n");
        speed = 0;

        deltaHeading = obstacleLeft ? -30 : 30; // Turn right if there's an obstacle to our left, otherwise turn right

        if (frontSonar >= OBSTACLE_DISTANCE + 1000) { // Object no longer in the near distance, return to wandering
            currentState = WANDER;
            startWanderX = myRobot->getX();
            startWanderY = myRobot->getY();
        }
        break;

    case TURN_RANDOMLY:
        printf("Turning randomly \n");
        speed = 0;

        // Move at a random angle between 20-160
        deltaHeading = randomBetween(20, 160);

        if (randomBetween(0, 1) == 0) {
            deltaHeading = -deltaHeading;
        }

        if (startedRandom.mSecSince() > 2000) {
            currentState = WANDER;
            startWanderX = myRobot->getX();
            startWanderY = myRobot->getY();
            wanderDistance = randomBetween(500, 1500);
        }
        break;

    case FOLLOW_WALL_LEFT:
        printf("Following wall left \n");
        speed = FULL_SPEED;

        // Find error
        if (leftSonar < (2 * FOLLOW_WALL_DISTANCE)) { // Left < 1m
            error = (FOLLOW_WALL_DISTANCE - leftSonar);
            deltaHeading = -updatePID(error, leftSonar);
        } else {
            // No error, return to wandering
            currentState = WANDER;
            startWanderX = myRobot->getX();
            startWanderY = myRobot->getY();
            wanderDistance = randomBetween(500, 1500);
        }

        // Ensure we are still checking front sonar even when following the wall, incase anything is in front of us at the end of the wall
        if (frontSonar < (OBSTACLE_DISTANCE + 1000)) {
            currentState = OBSTACLE_INFRONT;
            speed = 0;
            deltaHeading = 0;
            obstacleLeft = (leftSonar < rightSonar);
        }

        break;

    case FOLLOW_WALL_RIGHT:
        printf("Following wall right \n");
        speed = FULL_SPEED;

        // Find error
        if (rightSonar < (2 * FOLLOW_WALL_DISTANCE)) { // Right < 1m
            error = -(rightSonar - FOLLOW_WALL_DISTANCE);
            deltaHeading = updatePID(error, rightSonar);
        } else {
            // No error, return to wandering
            currentState = WANDER;
            startWanderX = myRobot->getX();
            startWanderY = myRobot->getY();
            wanderDistance = randomBetween(500, 1500);
        }

        // Ensure we are still checking front sonar even when following the wall, incase anything is in front of us at the end of the wall
        if (frontSonar < (OBSTACLE_DISTANCE + 1000)) {
            currentState = OBSTACLE_INFRONT;
            speed = 0;
            deltaHeading = 0;
            obstacleLeft = (leftSonar < rightSonar);
        }
        break;
    }

    desiredState.reset(); // reset the desired state (must be done)
    desiredState.setVel(speed); // set the speed of the robot in the desired state
    desiredState.setDeltaHeading(deltaHeading); // set the new angle

    return &desiredState; // give the desired state to the robot for actioning
}

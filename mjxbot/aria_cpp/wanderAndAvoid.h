// The seed report's Appendix B (Header File), transcribed verbatim from
// robot-controller-report.txt with the PDF line numbers stripped; the only
// change: the two comments the PDF wrapped onto a second line are re-joined onto one line.
// Signatures

class FSM: public ArAction // Class action inherits from ArAction
{
public:
    FSM(); // Constructor
    virtual ~FSM() {} // Destructor
    virtual ArActionDesired * fire(ArActionDesired d); // Body of the action
    ArActionDesired desiredState; // Holds state of the robot that we wish to action

    int speed; // Speed of the robot in mm/s
    double deltaHeading; // Change in heading

    enum state {
        WANDER,
        FOLLOW_WALL_LEFT,
        FOLLOW_WALL_RIGHT,
        OBSTACLE_INFRONT,
        TURN_RANDOMLY
    };

    // Reading
    double leftSonar;
    double rightSonar;
    double frontSonar;

    // FSM state
    state currentState;

    // Starting wander coordinates
    double startWanderX, startWanderY;
    double wanderDistance;

    // Control variables
    double error; // Current error
    double output; // Final output signal

    ArTime startedRandom;
    int randomWaitDistance;

    // speeds
    #define FULL_SPEED 500 // 0.5m/s

    // distance thresholds
    #define OBSTACLE_DISTANCE 100 // will not come into 0.1m of obstacles
    #define FIND_WALL_DISTANCE 1000 // follow any wall edges detected within 1.0m
    #define FOLLOW_WALL_DISTANCE 500 // at a constant distance of 0.5m
};

/* Interrupt handlers of the RTIC app's device module (src/pac.rs): default handler
   unless the app defines one (RTIC's software-task dispatcher does). */
PROVIDE(I2S = DefaultHandler);
